// RGB-D depth sequences on disk: 7-Scenes and TUM RGB-D layouts, read into one DepthLog value.
#pragma once

#include <voxfuse/core/types.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace voxfuse::io {

struct DepthFrame {
  std::string depth_path;              ///< full path of the 16-bit depth PNG
  double timestamp = 0.0;              ///< [s]; 7-Scenes has none, so frame index / 30 Hz
  std::optional<Pose> T_world_camera;  ///< ground truth when known (missing or non-finite pose -> nullopt)
};

struct DepthLog {
  PinholeCamera camera;         ///< depth camera intrinsics; width/height from the first depth PNG
  double depth_scale = 1000.0;  ///< PNG units per metre: 1000 for 7-Scenes (mm), 5000 for TUM
  std::vector<DepthFrame> frames;
  std::string layout;  ///< "7scenes" or "tum"
};

/// 7-Scenes layout (also what WriteSevenScenesLog and `voxfuse simulate` produce):
///   <dir>/frames/frame-NNNNNN.depth.png + frame-NNNNNN.pose.txt (4x4 row-major camera-to-world, metres)
///   or the same files directly in <dir> (original 7-Scenes seq-XX folders);
///   camera-intrinsics.txt (3x3 K) in <dir> or beside the frames, else the 7-Scenes nominal fx=fy=585, cx=320,
///   cy=240; optional depth-scale.txt (one number, units per metre), else 1000.
/// Frames are sorted by number; timestamp = number / 30.
/// @throw voxfuse::Error naming the folder or file when no frames exist or a file is malformed.
DepthLog ReadSevenScenesLog(const std::filesystem::path& dir);

/// TUM RGB-D layout: <dir>/depth.txt ("timestamp filename" per line, '#' comments), <dir>/groundtruth.txt
/// (TUM trajectory, optional). Each depth frame gets the ground-truth pose with the nearest timestamp if it is
/// within 0.02 s (otherwise nullopt). depth_scale 5000. Intrinsics: <dir>/camera.txt or <dir>/intrinsics.txt
/// holding "fx fy cx cy" (optionally followed by more numbers, ignored; '#' comments allowed), else the TUM
/// fr1 defaults fx=517.3 fy=516.5 cx=318.6 cy=255.3. Width/height from the first depth PNG.
/// @throw voxfuse::Error naming the file when depth.txt is missing or malformed.
DepthLog ReadTumLog(const std::filesystem::path& dir);

/// Chooses by layout: depth.txt present -> TUM, otherwise 7-Scenes. @throw voxfuse::Error naming the folder.
DepthLog ReadDepthLog(const std::filesystem::path& dir);

/// Depth of frame `index` in metres. @throw voxfuse::Error when out of range or the PNG is bad.
DepthImage LoadDepthFrame(const DepthLog& log, size_t index);

/// Writes frames in the 7-Scenes layout under <dir> (created if missing): camera-intrinsics.txt,
/// depth-scale.txt, frames/frame-NNNNNN.depth.png and .pose.txt. Each file is written atomically.
/// @throw voxfuse::Error naming the file on failure or when an image size differs from the camera.
void WriteSevenScenesLog(const std::filesystem::path& dir, const PinholeCamera& camera, double depth_scale,
                         const std::vector<std::pair<DepthImage, Pose>>& frames);

}  // namespace voxfuse::io
