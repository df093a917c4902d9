// Shared benchmark inputs, loaded once: the real 7-Scenes depth frames, the real lidar pair as a 20-scan log and
// simulated 64x2048 terrain scans. Every peer gets the same measurements and poses.
#pragma once

#include <voxfuse/core/types.hpp>

#include <string>
#include <vector>

namespace voxfuse::bench {

struct DepthFrames {
  PinholeCamera camera;
  std::vector<DepthImage> depth_m;
  std::vector<Pose> T_world_camera;
  size_t valid_pixels = 0;  ///< pixels with depth in (0, kDepthMax_m], over all frames
};

/// All posed frames of ../shared/data/sevenscenes_tsdf_fusion (150); empty when the dataset is missing.
const DepthFrames& SevenScenesFrames();

struct Scans {
  std::string name;
  std::vector<PointCloud> points_sensor;  ///< points in range [kScanMinRange_m, kScanMaxRange_m] only
  std::vector<Pose> T_world_sensor;
  std::vector<std::vector<Eigen::Vector3d>> points_world;  ///< the same points in the world frame (VDBFusion)
  size_t points = 0;                                       ///< over all scans
};

/// The real fast_gicp pair (../shared/data/lidar_pair_fast_gicp) as the log pcd_pair_to_kitti.py writes with
/// REPEAT 10: target at identity, source at relative.txt, alternating, 20 scans. Empty when the data is missing.
const Scans& PairLogScans();

/// Four simulated 64-beam scans (2048 steps per revolution) of the terrain scene, about 1 m apart.
const Scans& TerrainScans();

constexpr double kTruncVoxels = 3.0;  ///< truncation = 3 voxels for every configuration
constexpr double kDepthMax_m = 5.0;
// voxfuse's default ScanIntegrationConfig range; points outside it are dropped before any integrator sees them
// (VDBFusion has no range limit), so both integrate exactly the same points.
constexpr double kScanMinRange_m = 0.5;
constexpr double kScanMaxRange_m = 100.0;

}  // namespace voxfuse::bench
