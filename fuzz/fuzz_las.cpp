// Fuzz target: LAS 1.0-1.4 (point formats 0-10), through the cloud reader.
#include "fuzz_input.hpp"

#include <voxfuse/io/las.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = voxfuse::fuzz::InputFile(data, size, "cloud.las");
  return voxfuse::fuzz::Run([&] { voxfuse::io::ReadLas(file); });
}
