#include <voxfuse/io/imu_csv.hpp>

#include <voxfuse/io/atomic_file.hpp>

#include "file_util.hpp"
#include "pose_util.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using detail::Fail;

std::vector<std::string_view> SplitCommas(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    fields.push_back(detail::Trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

}  // namespace

ImuLog ReadEurocImuCsv(const fs::path& file, const ImuCsvOptions& options) {
  if (!(options.max_gap_factor > 1.0)) Fail(file, "ImuCsvOptions::max_gap_factor must be > 1");
  const std::string text = detail::ReadFileBytes(file, "IMU CSV file");
  detail::LineReader lines(text);
  std::string_view line;
  std::vector<std::int64_t> stamps;
  std::vector<double> values;
  std::vector<size_t> line_numbers;
  while (lines.Next(line)) {
    const auto trimmed = detail::Trim(line);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    const std::string where = "line " + std::to_string(lines.line_number());
    const auto fields = SplitCommas(trimmed);
    if (fields.size() != 7)
      Fail(file, where + ": expected 7 comma-separated fields (timestamp, 3 gyro, 3 accel), got " +
                     std::to_string(fields.size()));
    const auto stamp = detail::ParseOrFail<std::int64_t>(fields[0], file, where + ": timestamp [ns]");
    if (!stamps.empty() && stamp <= stamps.back())
      Fail(file, where + ": timestamp " + std::to_string(stamp) + " is not after the previous one (" +
                     std::to_string(stamps.back()) + ")");
    for (size_t i = 1; i < 7; ++i) {
      const double v = detail::ParseOrFail<double>(fields[i], file, where + ": field " + std::to_string(i + 1));
      if (!std::isfinite(v)) Fail(file, where + ": field " + std::to_string(i + 1) + " is not finite");
      values.push_back(v);
    }
    stamps.push_back(stamp);
    line_numbers.push_back(lines.line_number());
  }
  if (stamps.size() < 2) Fail(file, "fewer than 2 IMU samples");
  std::vector<std::int64_t> steps(stamps.size() - 1);
  for (size_t i = 1; i < stamps.size(); ++i) steps[i - 1] = stamps[i] - stamps[i - 1];
  std::vector<std::int64_t> sorted = steps;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = static_cast<double>(sorted[sorted.size() / 2]);
  for (size_t i = 0; i < steps.size(); ++i)
    if (static_cast<double>(steps[i]) > options.max_gap_factor * median)
      Fail(file, "line " + std::to_string(line_numbers[i + 1]) + ": gap of " +
                     std::to_string(static_cast<double>(steps[i]) * 1e-6) +
                     " ms after the previous sample (median step " + std::to_string(median * 1e-6) + " ms)");
  ImuLog log;
  log.timestamps_ns = std::move(stamps);
  log.samples = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>>(
      values.data(), static_cast<Eigen::Index>(log.timestamps_ns.size()), 6);
  return log;
}

void WriteEurocImuCsv(const fs::path& file, const ImuLog& log) {
  if (log.samples.cols() != 6 || static_cast<size_t>(log.samples.rows()) != log.timestamps_ns.size())
    Fail(file, "IMU log must have N x 6 samples for N timestamps");
  std::string out =
      "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
      "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  out.reserve(out.size() + log.size() * 140);
  for (size_t i = 0; i < log.size(); ++i) {
    out += std::to_string(log.timestamps_ns[i]);
    for (int c = 0; c < 6; ++c) out += "," + detail::FormatExact(log.samples(static_cast<Eigen::Index>(i), c));
    out += "\n";
  }
  WriteFileAtomically(file, out);
}

}  // namespace voxfuse::io
