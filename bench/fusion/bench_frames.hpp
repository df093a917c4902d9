// Shared benchmark inputs: real 7-Scenes depth frames and ~130k-point simulated lidar scans, loaded once.
#pragma once

#include <voxfuse/core/types.hpp>

#include <vector>

namespace voxfuse::bench {

struct DepthFrames {
  PinholeCamera camera;
  std::vector<DepthImage> depth_m;
  std::vector<Pose> T_world_camera;
  size_t valid_pixels = 0;  ///< over all frames
};

/// The first 30 frames of ../shared/data/sevenscenes_tsdf_fusion; empty when the dataset is missing.
const DepthFrames& SevenScenesFrames();

struct Scans {
  std::vector<PointCloud> points_sensor;
  std::vector<Pose> T_world_sensor;
  size_t points = 0;  ///< over all scans
};

/// Four simulated 64-beam scans (2048 steps per revolution) of the terrain scene, about 1 m apart.
const Scans& TerrainScans();

constexpr double kTruncVoxels = 3.0;  ///< truncation = 3 voxels for every depth configuration
constexpr double kDepthMax_m = 5.0;

}  // namespace voxfuse::bench
