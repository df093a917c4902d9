// Fuzz target: PLY clouds (ascii, binary little and big endian).
#include "fuzz_input.hpp"

#include <voxfuse/io/point_cloud_io.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = voxfuse::fuzz::InputFile(data, size, "cloud.ply");
  return voxfuse::fuzz::Run([&] { voxfuse::io::ReadPly(file); });
}
