#include <voxfuse/io/kitti.hpp>

#include <voxfuse/io/atomic_file.hpp>
#include <voxfuse/io/trajectory_io.hpp>

#include "file_util.hpp"
#include "pose_util.hpp"

#include <algorithm>
#include <cstdio>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using detail::Fail;

constexpr size_t kRecordBytes = 16;  // float32 x y z intensity

std::optional<Pose> ReadCalibTr(const fs::path& file) {
  const std::string text = detail::ReadFileBytes(file, "KITTI calibration file");
  detail::LineReader lines(text);
  std::string_view line;
  while (lines.Next(line)) {
    auto words = detail::SplitWords(line);
    if (words.empty() || (words[0] != "Tr:" && words[0] != "Tr_velo_cam:" && words[0] != "Tr_velo_to_cam:")) continue;
    const std::string where = "line " + std::to_string(lines.line_number()) + " (" + std::string(words[0]) + ")";
    if (words.size() != 13) Fail(file, where + ": expected 12 numbers");
    double m[12];
    for (int i = 0; i < 12; ++i) m[i] = detail::ParseOrFail<double>(words[i + 1], file, where);
    return detail::PoseFromRowMajor(m, 12, file, where);
  }
  return std::nullopt;
}

}  // namespace

PointCloud ReadKittiScan(const fs::path& file) {
  const std::string bytes = detail::ReadFileBytes(file, "KITTI scan");
  if (bytes.size() % kRecordBytes != 0)
    Fail(file, "KITTI scan size " + std::to_string(bytes.size()) +
                   " bytes is not a multiple of 16 (x y z intensity float32)");
  PointCloud scan;
  const size_t n = bytes.size() / kRecordBytes;
  scan.points.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const char* r = bytes.data() + i * kRecordBytes;
    const Eigen::Vector3d p(detail::LoadAt<float>(r), detail::LoadAt<float>(r + 4), detail::LoadAt<float>(r + 8));
    if (p.allFinite()) scan.points.push_back(p);
  }
  return scan;
}

void WriteKittiScan(const fs::path& file, const PointCloud& scan) {
  detail::ByteWriter out;
  out.Reserve(scan.size() * kRecordBytes);
  for (const auto& p : scan.points) {
    for (int a = 0; a < 3; ++a) out.Put(static_cast<float>(p[a]));
    out.Put(0.0f);
  }
  WriteFileAtomically(file, out.bytes());
}

std::vector<Pose> ReadKittiPoses(const fs::path& file) { return ReadKittiTrajectory(file).poses; }

KittiLog ReadKittiLog(const fs::path& dir, const std::optional<fs::path>& poses_file) {
  if (!fs::is_directory(dir)) Fail(dir, "no such folder (expected a KITTI log)");
  const fs::path scans_dir = fs::is_directory(dir / "velodyne") ? dir / "velodyne" : dir;
  KittiLog log;
  for (const auto& entry : fs::directory_iterator(scans_dir))
    if (entry.is_regular_file() && detail::LowerExtension(entry.path()) == "bin")
      log.scan_paths.push_back(entry.path().string());
  if (log.scan_paths.empty()) Fail(scans_dir, "no .bin scans (expected velodyne/NNNNNN.bin)");
  std::sort(log.scan_paths.begin(), log.scan_paths.end());

  if (fs::exists(dir / "calib.txt")) log.T_cam_velo = ReadCalibTr(dir / "calib.txt");
  const fs::path poses = poses_file ? *poses_file : dir / "poses.txt";
  if (poses_file || fs::exists(poses)) {
    log.T_world_cam = ReadKittiPoses(poses);
    if (log.T_world_cam.size() != log.scan_paths.size())
      Fail(poses, std::to_string(log.T_world_cam.size()) + " poses for " + std::to_string(log.scan_paths.size()) +
                      " scans in " + scans_dir.string());
    const Pose T_cam_velo = log.T_cam_velo.value_or(Pose::Identity());
    for (const Pose& T_world_cam : log.T_world_cam) log.T_world_velo.push_back(T_world_cam * T_cam_velo);
  }
  return log;
}

void WriteKittiLog(const fs::path& dir, const std::vector<PointCloud>& scans, const std::vector<Pose>& T_world_velo) {
  if (scans.size() != T_world_velo.size())
    Fail(dir, std::to_string(scans.size()) + " scans but " + std::to_string(T_world_velo.size()) + " poses");
  std::error_code ec;
  fs::create_directories(dir / "velodyne", ec);
  if (ec) Fail(dir, "cannot create folder: " + ec.message());
  for (size_t i = 0; i < scans.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06zu.bin", i);
    WriteKittiScan(dir / "velodyne" / name, scans[i]);
  }
  Trajectory trajectory;
  trajectory.poses = T_world_velo;
  trajectory.timestamps.resize(T_world_velo.size());
  WriteKittiTrajectory(dir / "poses.txt", trajectory);
}

}  // namespace voxfuse::io
