// Fuzz target: TUM RGB-D depth logs: depth.txt, groundtruth.txt, camera.txt and the PNG depth.txt names, split by kFileSeparator.
#include "fuzz_input.hpp"

#include <voxfuse/io/depth_log.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto dir = voxfuse::fuzz::InputFolder(data, size, {"depth.txt", "groundtruth.txt", "camera.txt", "depth/1.png"});
  return voxfuse::fuzz::Run([&] {
    const auto log = voxfuse::io::ReadTumLog(dir);
    for (size_t i = 0; i < log.frames.size() && i < 4; ++i) voxfuse::io::LoadDepthFrame(log, i);
  });
}
