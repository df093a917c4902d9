// Fuzz target: EuRoC IMU CSV logs.
#include "fuzz_input.hpp"

#include <voxfuse/io/imu_csv.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = voxfuse::fuzz::InputFile(data, size, "imu.csv");
  return voxfuse::fuzz::Run([&] { voxfuse::io::ReadEurocImuCsv(file); });
}
