// Fuzz target: KITTI stereo calibration (calib.txt with P0 / P1 of the rectified cameras).
#include "fuzz_input.hpp"

#include <voxfuse/stereo/calibration.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = voxfuse::fuzz::InputFile(data, size, "calib.txt");
  return voxfuse::fuzz::Run([&] { voxfuse::stereo::ReadKittiStereo(file, 1241, 376); });
}
