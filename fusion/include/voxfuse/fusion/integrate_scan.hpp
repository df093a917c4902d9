// TSDF integration of an unorganised lidar scan (points in the sensor frame) into a Volume.
#pragma once

#include <voxfuse/core/volume.hpp>
#include <voxfuse/fusion/integration_config.hpp>

#include <vector>

namespace voxfuse {

struct ScanIntegrationConfig {
  double min_range_m = 0.5;    ///< points closer than this to the sensor are ignored [m]
  double max_range_m = 100.0;  ///< points farther than this are ignored [m]
  Weighting weighting = Weighting::kConstant;
  float max_weight = 256.0f;   ///< weights saturate here, so later observations can overwrite old ones
  bool space_carving = false;  ///< also clear (set to +truncation) the free space in front of the band, from min_range
  int num_threads = 0;         ///< 0 = OpenMP default
  /// Width of the range image's azimuth bins [deg]; 0 = estimated from the scan (the typical azimuth gap
  /// between neighbouring returns of one ring), 0.2 deg for scans too sparse to tell. IntegrateScan only.
  double azimuth_resolution_deg = 0.0;
  /// Elevations of the lidar's beams [deg], one range-image row each; empty = the rings found in the scan's
  /// elevation histogram, or (no ring structure) uniform rows of the azimuth resolution. IntegrateScan only.
  std::vector<double> beam_elevations_deg;
  /// Fuse the points' colours (PointCloud::colors, one per point) into the volume's colour grid.
  bool integrate_color = false;
};

/// Fuses one scan taken from T_world_sensor, projectively: the valid points (finite, range within
/// [min_range_m, max_range_m]) are binned into a spherical range image in the sensor frame (rows = beams,
/// columns = azimuth bins, see the config), keeping the nearest return of each bin (of several returns of one
/// beam direction the first surface wins; farther ones would carve through it). The 8^3 leaves that a bin's
/// band [range - truncation, range + truncation] can reach (with space_carving: [min_range, range +
/// truncation]) are allocated, and every voxel of them is projected into the image (in parallel over leaves)
/// and updated with sdf = (bin range) - (voxel range), i.e. along the voxel's ray, from its own bin when that
/// puts it within +-truncation, else from the nearest bin (one row or two columns away at most) within half a
/// voxel diagonal of its centre that does (a beam crossing its cell: keeps silhouettes and the edges of the
/// field of view observed); failing both it
/// is skipped (occluded or unobserved), or with carving set to +truncation when its own bin sees it as free
/// space beyond min_range. Weighted running average with the weight capped at max_weight (and colour when
/// asked). Voxels never updated stay inactive.
/// Deterministic: the result does not depend on num_threads.
/// @throw voxfuse::Error (before anything is written) on invalid parameters or pose, or when a point or the
/// sensor lies beyond the volume's index range.
IntegrationStats IntegrateScan(Volume& volume, const PointCloud& points_sensor, const Pose& T_world_sensor,
                               const ScanIntegrationConfig& config = {});

}  // namespace voxfuse
