#include <voxfuse/io/depth_log.hpp>

#include <voxfuse/io/atomic_file.hpp>
#include <voxfuse/io/image_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>

#include "file_util.hpp"
#include "pose_util.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <regex>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using detail::Fail;

constexpr double kSevenScenesRateHz = 30.0;
constexpr double kTumMaxTimeDifference_s = 0.02;

// PNG stores width and height big-endian at bytes 16..23 (IHDR is always the first chunk).
std::pair<int, int> PngSize(const fs::path& file) {
  const std::string bytes = detail::ReadFileBytes(file, "PNG file");
  if (bytes.size() < 24 || bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0 || bytes.compare(12, 4, "IHDR") != 0)
    Fail(file, "not a PNG file");
  auto be32 = [&](size_t at) {
    return (static_cast<unsigned char>(bytes[at]) << 24) | (static_cast<unsigned char>(bytes[at + 1]) << 16) |
           (static_cast<unsigned char>(bytes[at + 2]) << 8) | static_cast<unsigned char>(bytes[at + 3]);
  };
  return {static_cast<int>(be32(16)), static_cast<int>(be32(20))};
}

std::vector<double> ReadNumbers(const fs::path& file, const char* kind) {
  const std::string text = detail::ReadFileBytes(file, kind);
  std::vector<double> values;
  detail::LineReader lines(text);
  std::string_view line;
  while (lines.Next(line)) {
    const auto trimmed = detail::Trim(line);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    for (auto word : detail::SplitWords(trimmed))
      values.push_back(detail::ParseOrFail<double>(word, file, "line " + std::to_string(lines.line_number())));
  }
  return values;
}

PinholeCamera CameraFromK(const fs::path& file) {
  const auto k = ReadNumbers(file, "camera intrinsics file");
  if (k.size() != 9) Fail(file, "expected a 3x3 intrinsics matrix (9 numbers), got " + std::to_string(k.size()));
  if (!(k[0] > 0.0) || !(k[4] > 0.0) || std::abs(k[8] - 1.0) > 1e-9)
    Fail(file, "not a pinhole K matrix (need fx > 0, fy > 0, K[2][2] = 1)");
  PinholeCamera camera;
  camera.fx = k[0];
  camera.cx = k[2];
  camera.fy = k[4];
  camera.cy = k[5];
  return camera;
}

void SetSizeFromFirstFrame(DepthLog& log) {
  if (log.frames.empty()) return;
  const auto [width, height] = PngSize(log.frames.front().depth_path);
  log.camera.width = width;
  log.camera.height = height;
}

}  // namespace

DepthLog ReadSevenScenesLog(const fs::path& dir) {
  if (!fs::is_directory(dir)) Fail(dir, "no such folder (expected a 7-Scenes depth log)");
  const fs::path frames_dir = fs::is_directory(dir / "frames") ? dir / "frames" : dir;
  DepthLog log;
  log.layout = "7scenes";
  // Intrinsics: top level, then beside the frames, else 7-Scenes nominal values.
  log.camera.fx = log.camera.fy = 585.0;
  log.camera.cx = 320.0;
  log.camera.cy = 240.0;
  for (const fs::path& k : {dir / "camera-intrinsics.txt", frames_dir / "camera-intrinsics.txt"})
    if (fs::exists(k)) {
      log.camera = CameraFromK(k);
      break;
    }
  if (fs::exists(dir / "depth-scale.txt")) {
    const auto s = ReadNumbers(dir / "depth-scale.txt", "depth scale file");
    if (s.size() != 1 || !(s[0] > 0.0)) Fail(dir / "depth-scale.txt", "expected one positive number (units per metre)");
    log.depth_scale = s[0];
  }

  static const std::regex kName(R"(frame-(\d+)\.depth\.png)");
  std::vector<std::pair<long, fs::path>> found;
  for (const auto& entry : fs::directory_iterator(frames_dir)) {
    std::smatch match;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, match, kName)) found.emplace_back(std::stol(match[1].str()), entry.path());
  }
  if (found.empty()) Fail(frames_dir, "no frame-NNNNNN.depth.png files (not a 7-Scenes depth log)");
  std::sort(found.begin(), found.end());
  for (const auto& [number, depth_path] : found) {
    DepthFrame frame;
    frame.depth_path = depth_path.string();
    frame.timestamp = static_cast<double>(number) / kSevenScenesRateHz;
    const std::string stem = depth_path.filename().string();
    const fs::path pose_path =
        frames_dir / (stem.substr(0, stem.size() - std::string(".depth.png").size()) + ".pose.txt");
    if (fs::exists(pose_path)) {
      const auto m = ReadNumbers(pose_path, "pose file");
      if (m.size() != 16) Fail(pose_path, "expected a 4x4 matrix (16 numbers), got " + std::to_string(m.size()));
      // 7-Scenes marks lost tracking with non-finite poses: keep the frame, drop the pose.
      if (std::all_of(m.begin(), m.end(), [](double v) { return std::isfinite(v); }))
        frame.T_world_camera = detail::PoseFromRowMajor(m.data(), 16, pose_path, "4x4 pose");
    }
    log.frames.push_back(std::move(frame));
  }
  SetSizeFromFirstFrame(log);
  return log;
}

DepthLog ReadTumLog(const fs::path& dir) {
  const fs::path list = dir / "depth.txt";
  const std::string text = detail::ReadFileBytes(list, "TUM depth list (depth.txt)");
  DepthLog log;
  log.layout = "tum";
  log.depth_scale = 5000.0;
  log.camera.fx = 517.3;  // TUM fr1 depth/colour camera (vision.in.tum.de calibration)
  log.camera.fy = 516.5;
  log.camera.cx = 318.6;
  log.camera.cy = 255.3;
  for (const fs::path& k : {dir / "camera.txt", dir / "intrinsics.txt"})
    if (fs::exists(k)) {
      const auto v = ReadNumbers(k, "camera intrinsics file");
      if (v.size() < 4 || !(v[0] > 0.0) || !(v[1] > 0.0)) Fail(k, "expected 'fx fy cx cy' with positive focal lengths");
      log.camera.fx = v[0];
      log.camera.fy = v[1];
      log.camera.cx = v[2];
      log.camera.cy = v[3];
      break;
    }

  detail::LineReader lines(text);
  std::string_view line;
  while (lines.Next(line)) {
    const auto trimmed = detail::Trim(line);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    const auto words = detail::SplitWords(trimmed);
    const std::string where = "line " + std::to_string(lines.line_number());
    if (words.size() < 2) Fail(list, where + ": expected 'timestamp filename'");
    DepthFrame frame;
    frame.timestamp = detail::ParseOrFail<double>(words[0], list, where);
    frame.depth_path = (dir / std::string(words[1])).string();
    log.frames.push_back(std::move(frame));
  }
  if (log.frames.empty()) Fail(list, "no depth frames listed");

  if (fs::exists(dir / "groundtruth.txt")) {
    const Trajectory truth = ReadTumTrajectory(dir / "groundtruth.txt");
    std::vector<size_t> order(truth.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](size_t a, size_t b) { return truth.timestamps[a] < truth.timestamps[b]; });
    for (DepthFrame& frame : log.frames) {
      // Nearest ground-truth stamp by binary search over the sorted stamps.
      auto it = std::lower_bound(order.begin(), order.end(), frame.timestamp,
                                 [&](size_t i, double t) { return truth.timestamps[i] < t; });
      double best = kTumMaxTimeDifference_s;
      std::optional<size_t> best_index;
      for (auto candidate : {it, it == order.begin() ? order.end() : it - 1}) {
        if (candidate == order.end()) continue;
        const double dt = std::abs(truth.timestamps[*candidate] - frame.timestamp);
        if (dt <= best) best = dt, best_index = *candidate;
      }
      if (best_index) frame.T_world_camera = truth.poses[*best_index];
    }
  }
  SetSizeFromFirstFrame(log);
  return log;
}

DepthLog ReadDepthLog(const fs::path& dir) {
  if (!fs::is_directory(dir)) Fail(dir, "no such folder (expected a depth log)");
  if (fs::exists(dir / "depth.txt")) return ReadTumLog(dir);
  return ReadSevenScenesLog(dir);
}

DepthImage LoadDepthFrame(const DepthLog& log, size_t index) {
  if (index >= log.frames.size())
    throw Error("depth log: frame index " + std::to_string(index) + " out of range (" +
                std::to_string(log.frames.size()) + " frames)");
  DepthImage depth = ReadDepthPng(log.frames[index].depth_path, log.depth_scale);
  if (depth.width != log.camera.width || depth.height != log.camera.height)
    Fail(log.frames[index].depth_path, "image is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
                                           " but the log's camera is " + std::to_string(log.camera.width) + "x" +
                                           std::to_string(log.camera.height));
  return depth;
}

void WriteSevenScenesLog(const fs::path& dir, const PinholeCamera& camera, double depth_scale,
                         const std::vector<std::pair<DepthImage, Pose>>& frames) {
  std::error_code ec;
  fs::create_directories(dir / "frames", ec);
  if (ec) Fail(dir, "cannot create folder: " + ec.message());
  using detail::FormatExact;
  WriteFileAtomically(dir / "camera-intrinsics.txt", FormatExact(camera.fx) + " 0 " + FormatExact(camera.cx) + "\n0 " +
                                                         FormatExact(camera.fy) + " " + FormatExact(camera.cy) +
                                                         "\n0 0 1\n");
  WriteFileAtomically(dir / "depth-scale.txt", FormatExact(depth_scale) + "\n");
  for (size_t i = 0; i < frames.size(); ++i) {
    char stem[32];
    std::snprintf(stem, sizeof(stem), "frame-%06zu", i);
    const fs::path depth_path = dir / "frames" / (std::string(stem) + ".depth.png");
    const DepthImage& depth = frames[i].first;
    if (depth.width != camera.width || depth.height != camera.height)
      Fail(depth_path, "depth image is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
                           " but the camera is " + std::to_string(camera.width) + "x" + std::to_string(camera.height));
    WriteDepthPng16(depth_path, depth, depth_scale);
    WritePoseMatrix(dir / "frames" / (std::string(stem) + ".pose.txt"), frames[i].second);
  }
}

}  // namespace voxfuse::io
