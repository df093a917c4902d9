// Fuzz target: EuRoC camera calibration (sensor.yaml, read with yaml-cpp).
#include "fuzz_input.hpp"

#include <voxfuse/stereo/calibration.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = voxfuse::fuzz::InputFile(data, size, "sensor.yaml");
  return voxfuse::fuzz::Run([&] { voxfuse::stereo::ReadEurocCamera(file); });
}
