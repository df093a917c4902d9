// Fuzz target: KITTI lidar logs: poses.txt, calib.txt and one scan, split by kFileSeparator.
#include "fuzz_input.hpp"

#include <voxfuse/io/kitti.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto dir = voxfuse::fuzz::InputFolder(data, size, {"poses.txt", "calib.txt", "velodyne/000000.bin"});
  return voxfuse::fuzz::Run([&] { voxfuse::io::ReadKittiLog(dir); });
}
