// Fuzz target: LAZ (LASzip pointwise and layered chunked compressors).
#include "fuzz_input.hpp"

#include <voxfuse/io/las.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = voxfuse::fuzz::InputFile(data, size, "cloud.laz");
  return voxfuse::fuzz::Run([&] { voxfuse::io::ReadLas(file); });
}
