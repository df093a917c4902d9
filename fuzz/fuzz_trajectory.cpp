// Fuzz target: TUM and KITTI trajectories and 4x4 pose files (the first byte picks the reader).
#include "fuzz_input.hpp"

#include <voxfuse/io/trajectory_io.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto file = voxfuse::fuzz::InputFile(data + 1, size - 1, "trajectory.txt");
  return voxfuse::fuzz::Run([&] {
    switch (data[0] % 3) {
      case 0: voxfuse::io::ReadTumTrajectory(file); break;
      case 1: voxfuse::io::ReadKittiTrajectory(file); break;
      default: voxfuse::io::ReadPoseMatrix(file); break;
    }
  });
}
