// Fuzz target: 7-Scenes depth logs: intrinsics, depth scale, one pose and one depth PNG, split by kFileSeparator.
#include "fuzz_input.hpp"

#include <voxfuse/io/depth_log.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto dir = voxfuse::fuzz::InputFolder(
      data, size, {"camera-intrinsics.txt", "depth-scale.txt", "frame-000000.pose.txt", "frame-000000.depth.png"});
  return voxfuse::fuzz::Run([&] {
    const auto log = voxfuse::io::ReadSevenScenesLog(dir);
    for (size_t i = 0; i < log.frames.size(); ++i) voxfuse::io::LoadDepthFrame(log, i);
  });
}
