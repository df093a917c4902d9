// TSDF integration of an unorganised lidar scan (points in the sensor frame) into a Volume.
#pragma once

#include <voxfuse/core/volume.hpp>
#include <voxfuse/fusion/integration_config.hpp>

namespace voxfuse {

struct ScanIntegrationConfig {
  double min_range_m = 0.5;    ///< points closer than this to the sensor are ignored [m]
  double max_range_m = 100.0;  ///< points farther than this are ignored [m]
  Weighting weighting = Weighting::kConstant;
  float max_weight = 256.0f;   ///< weights saturate here, so later observations can overwrite old ones
  bool space_carving = false;  ///< also clear the voxels each ray crosses in front of the band, from min_range
  int num_threads = 0;         ///< 0 = OpenMP default
};

/// Fuses one scan taken from T_world_sensor. Each ray from the sensor to a point updates the voxels it
/// crosses within +-truncation of the point (exact voxel traversal) with sdf = range - (distance of the voxel
/// centre along the ray), as a weighted running average with the weight capped at max_weight.
/// Non-finite points are skipped. Rays are grouped per 8^3 leaf and leaves are updated in parallel, each in
/// point order, so the result does not depend on num_threads. Voxels never updated stay inactive.
/// @throw voxfuse::Error (before anything is written) on invalid parameters or pose, or when a point or the
/// sensor lies beyond the volume's index range.
IntegrationStats IntegrateScan(Volume& volume, const PointCloud& points_sensor, const Pose& T_world_sensor,
                               const ScanIntegrationConfig& config = {});

}  // namespace voxfuse
