// Trajectories and single poses as text: TUM (t tx ty tz qx qy qz qw), KITTI (3x4 row-major), 4x4 matrices.
#pragma once

#include <voxfuse/core/types.hpp>

#include <filesystem>
#include <vector>

namespace voxfuse::io {

/// Timestamped poses (T_world_sensor), in file order. timestamps.size() == poses.size().
struct Trajectory {
  std::vector<double> timestamps;  ///< [s]; for KITTI files the line index
  std::vector<Pose> poses;
  size_t size() const { return poses.size(); }
  bool empty() const { return poses.empty(); }
};

/// TUM RGB-D format: one pose per line "timestamp tx ty tz qx qy qz qw"; '#' comments and blank lines skipped.
/// Quaternions are normalised. @throw voxfuse::Error naming the file and line on malformed lines.
Trajectory ReadTumTrajectory(const std::filesystem::path& file);
/// Writes TUM format with 17 significant digits (reads back exactly up to quaternion rounding). Atomic.
void WriteTumTrajectory(const std::filesystem::path& file, const Trajectory& trajectory);

/// KITTI odometry format: 12 numbers per line, the top 3x4 of the pose, row-major. timestamps = 0, 1, 2, ...
/// Rotations must be orthonormal to 1e-3 (they are re-orthonormalised). @throw voxfuse::Error naming file and line.
Trajectory ReadKittiTrajectory(const std::filesystem::path& file);
/// Writes KITTI format (17 significant digits, bit-exact round trip). Timestamps are not stored. Atomic.
void WriteKittiTrajectory(const std::filesystem::path& file, const Trajectory& trajectory);

/// A single pose as a 4x4 row-major text matrix (whitespace separated, 16 numbers, last row 0 0 0 1), such as
/// 7-Scenes frame poses or lidar_pair_fast_gicp/relative.txt. @throw voxfuse::Error naming the file.
Pose ReadPoseMatrix(const std::filesystem::path& file);
/// Writes a 4x4 row-major matrix, 17 significant digits. Atomic.
void WritePoseMatrix(const std::filesystem::path& file, const Pose& pose);

}  // namespace voxfuse::io
