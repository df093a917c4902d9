// IMU logs in the EuRoC MAV imu0/data.csv layout: "timestamp [ns], gyro x y z [rad/s], accel x y z [m/s^2]".
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <vector>

namespace voxfuse::io {

/// A uniformly sampled IMU log in file order. samples.rows() == timestamps_ns.size(); columns 0-2 are the angular
/// rate [rad/s], 3-5 the specific force [m/s^2] (gravity included), both in the sensor frame.
struct ImuLog {
  std::vector<std::int64_t> timestamps_ns;  ///< strictly increasing [ns]
  Eigen::MatrixXd samples;                  ///< N x 6
  size_t size() const { return timestamps_ns.size(); }
};

struct ImuCsvOptions {
  /// A step longer than max_gap_factor times the median step is a gap (dropped samples) and an error. 1.5 accepts
  /// the +-0.2 ms timestamp jitter of EuRoC's 5 ms steps and rejects a single dropped sample (a 10 ms step).
  double max_gap_factor = 1.5;
};

/// Reads an EuRoC imu0/data.csv: comma-separated, 7 numbers per row; lines starting with '#' (the header) and blank
/// lines are skipped; CRLF accepted. @throw voxfuse::Error naming the file and line for a row with another number
/// of fields or a field that is not a finite number, a timestamp not after the previous one, or a gap; naming the
/// file when it is missing or has fewer than 2 samples.
ImuLog ReadEurocImuCsv(const std::filesystem::path& file, const ImuCsvOptions& options = {});

/// Writes the same layout with the EuRoC header, 17 significant digits (reads back exactly). Atomic.
/// @throw voxfuse::Error naming the file when samples is not N x 6 with N == timestamps_ns.size().
void WriteEurocImuCsv(const std::filesystem::path& file, const ImuLog& log);

}  // namespace voxfuse::io
