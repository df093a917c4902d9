#include <voxfuse/io/trajectory_io.hpp>

#include <voxfuse/io/atomic_file.hpp>

#include "file_util.hpp"
#include "pose_util.hpp"

#include <Eigen/Geometry>

#include <string>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using detail::Fail;

std::string LineLabel(size_t line) { return "line " + std::to_string(line); }

// Parses every non-comment line into exactly `columns` numbers and hands them to `use`.
template <typename F>
void ForEachNumberLine(const fs::path& file, const char* kind, size_t columns, F&& use) {
  const std::string text = detail::ReadFileBytes(file, kind);
  detail::LineReader lines(text);
  std::string_view line;
  double values[16];
  while (lines.Next(line)) {
    const auto trimmed = detail::Trim(line);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    const auto words = detail::SplitWords(trimmed);
    const std::string where = LineLabel(lines.line_number());
    if (words.size() != columns)
      Fail(file, where + ": expected " + std::to_string(columns) + " numbers, got " + std::to_string(words.size()));
    for (size_t i = 0; i < columns; ++i) values[i] = detail::ParseOrFail<double>(words[i], file, where);
    use(values, where);
  }
}

void RequireConsistent(const Trajectory& trajectory, const fs::path& file) {
  if (trajectory.timestamps.size() != trajectory.poses.size())
    Fail(file, "trajectory has " + std::to_string(trajectory.timestamps.size()) + " timestamps for " +
                   std::to_string(trajectory.poses.size()) + " poses");
}

void AppendRow3x4(std::string& out, const Pose& pose) {
  const Eigen::Matrix4d m = pose.matrix();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) out += detail::FormatExact(m(r, c)) + ((r == 2 && c == 3) ? "\n" : " ");
}

}  // namespace

Trajectory ReadTumTrajectory(const fs::path& file) {
  Trajectory trajectory;
  ForEachNumberLine(file, "TUM trajectory", 8, [&](const double* v, const std::string& where) {
    trajectory.timestamps.push_back(v[0]);
    trajectory.poses.push_back(
        detail::PoseFromTranslationQuaternion(v[1], v[2], v[3], v[4], v[5], v[6], v[7], file, where));
  });
  return trajectory;
}

void WriteTumTrajectory(const fs::path& file, const Trajectory& trajectory) {
  RequireConsistent(trajectory, file);
  std::string out = "# timestamp tx ty tz qx qy qz qw\n";
  for (size_t i = 0; i < trajectory.size(); ++i) {
    const Pose& pose = trajectory.poses[i];
    const Eigen::Quaterniond q(pose.rotation());
    const Eigen::Vector3d t = pose.translation();
    for (double v : {trajectory.timestamps[i], t.x(), t.y(), t.z(), q.x(), q.y(), q.z()})
      out += detail::FormatExact(v) + " ";
    out += detail::FormatExact(q.w()) + "\n";
  }
  WriteFileAtomically(file, out);
}

Trajectory ReadKittiTrajectory(const fs::path& file) {
  Trajectory trajectory;
  ForEachNumberLine(file, "KITTI pose file", 12, [&](const double* v, const std::string& where) {
    trajectory.timestamps.push_back(static_cast<double>(trajectory.poses.size()));
    trajectory.poses.push_back(detail::PoseFromRowMajor(v, 12, file, where));
  });
  return trajectory;
}

void WriteKittiTrajectory(const fs::path& file, const Trajectory& trajectory) {
  std::string out;
  for (const Pose& pose : trajectory.poses) AppendRow3x4(out, pose);
  WriteFileAtomically(file, out);
}

Pose ReadPoseMatrix(const fs::path& file) {
  const std::string text = detail::ReadFileBytes(file, "pose matrix file");
  std::vector<double> values;
  detail::NumberScanner scanner(text, 0);
  double v = 0.0;
  while (!scanner.AtEnd()) {
    if (!scanner.Next(v))
      Fail(file, "pose matrix contains a non-number after " + std::to_string(values.size()) + " values");
    values.push_back(v);
    if (values.size() > 16) break;
  }
  if (values.size() != 16) Fail(file, "expected a 4x4 matrix (16 numbers), got " + std::to_string(values.size()));
  return detail::PoseFromRowMajor(values.data(), 16, file, "4x4 matrix");
}

void WritePoseMatrix(const fs::path& file, const Pose& pose) {
  std::string out;
  AppendRow3x4(out, pose);
  out += "0 0 0 1\n";
  WriteFileAtomically(file, out);
}

}  // namespace voxfuse::io
