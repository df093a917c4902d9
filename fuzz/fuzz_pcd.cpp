// Fuzz target: PCD clouds (ascii, binary, binary_compressed with LZF).
#include "fuzz_input.hpp"

#include <voxfuse/io/point_cloud_io.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = voxfuse::fuzz::InputFile(data, size, "cloud.pcd");
  return voxfuse::fuzz::Run([&] { voxfuse::io::ReadPcd(file); });
}
