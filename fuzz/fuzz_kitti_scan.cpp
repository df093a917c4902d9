// Fuzz target: KITTI velodyne .bin scans.
#include "fuzz_input.hpp"

#include <voxfuse/io/kitti.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = voxfuse::fuzz::InputFile(data, size, "scan.bin");
  return voxfuse::fuzz::Run([&] { voxfuse::io::ReadKittiScan(file); });
}
