// KITTI odometry lidar logs: velodyne/*.bin scans, poses.txt, calib.txt.
#pragma once

#include <voxfuse/core/types.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace voxfuse::io {

/// One velodyne scan: float32 records x y z intensity (sensor frame, metres). Intensity is dropped.
/// Non-finite points are dropped. @throw voxfuse::Error naming the file when missing or its size is not a
/// multiple of 16 bytes.
PointCloud ReadKittiScan(const std::filesystem::path& file);

/// Writes a scan as float32 x y z intensity (intensity 0). Atomic. @throw voxfuse::Error naming the file.
void WriteKittiScan(const std::filesystem::path& file, const PointCloud& scan);

/// KITTI poses file: 12 numbers per line (3x4 row-major), one pose per scan. @throw voxfuse::Error as
/// ReadKittiTrajectory (io/trajectory_io.hpp).
std::vector<Pose> ReadKittiPoses(const std::filesystem::path& file);

struct KittiLog {
  std::vector<std::string> scan_paths;  ///< velodyne/*.bin, sorted by file name
  /// Ground-truth poses as given (T_world_cam: KITTI poses are of the left camera), empty when no poses file.
  std::vector<Pose> T_world_cam;
  std::optional<Pose> T_cam_velo;  ///< calib.txt "Tr:" line (velodyne -> camera 0), when present
  /// Sensor poses T_world_velo = T_world_cam * T_cam_velo (T_cam_velo = identity without calib.txt).
  std::vector<Pose> T_world_velo;
};

/// Reads <dir>/velodyne/*.bin (or <dir>/*.bin), poses from `poses_file` if given, else <dir>/poses.txt when it
/// exists, and <dir>/calib.txt when it exists. Pose count must equal scan count.
/// @throw voxfuse::Error naming the folder or file when no scans exist, counts differ or files are malformed.
KittiLog ReadKittiLog(const std::filesystem::path& dir, const std::optional<std::filesystem::path>& poses_file = {});

/// Writes a simulated log readable by ReadKittiLog: velodyne/NNNNNN.bin, poses.txt (T_world_velo, since no
/// calib.txt is written, T_cam_velo = identity). @throw voxfuse::Error naming the file on failure.
void WriteKittiLog(const std::filesystem::path& dir, const std::vector<PointCloud>& scans,
                   const std::vector<Pose>& T_world_velo);

}  // namespace voxfuse::io
