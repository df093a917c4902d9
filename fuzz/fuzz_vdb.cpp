// Fuzz target: voxfuse maps (.vdb), through the checks that run before OpenVDB parses the file.
#include "fuzz_input.hpp"

#include <voxfuse/io/vdb_io.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = voxfuse::fuzz::InputFile(data, size, "map.vdb");
  return voxfuse::fuzz::Run([&] { voxfuse::io::LoadVolume(file, voxfuse::io::UnsealedMaps::kRefuse); });
}
