// The DEM of a fused TSDF volume: the highest observed zero crossing of every (x, y) voxel column.
#pragma once

#include <voxfuse/core/volume.hpp>
#include <voxfuse/fusion/elevation_map.hpp>

#include <optional>

namespace voxfuse {

struct DemFromVolumeConfig {
  double cell_size_m = 0.0;  ///< DEM cell edge [m]; 0 = the volume's voxel size
  float min_weight = 1.0f;   ///< both voxels of a crossing need at least this weight
  /// Map origin; default (-v/2, -v/2, 0) so that with cell = voxel each DEM cell is exactly one voxel column.
  std::optional<Eigen::Vector3d> origin_world;
  int num_threads = 0;  ///< 0 = OpenMP default; the result does not depend on it
};

/// For every voxel column, finds the highest k where tsdf(k) <= 0 < tsdf(k+1) (solid below, free space above,
/// both active with weight >= min_weight), interpolates the crossing linearly along z, and fuses one point per
/// column (at the voxel centre in x, y) into an ElevationMap with Welford statistics and no gating; a coarser
/// cell averages its columns. Runs over the active leaves only, so it needs no pass over the raw data.
/// @throw voxfuse::Error on a non-positive cell size or negative min_weight.
ElevationMap DemFromVolume(const Volume& volume, const DemFromVolumeConfig& config = {});

/// Shorthand for DemFromVolume(volume, {cell_size_m, min_weight}).
inline ElevationMap DemFromVolume(const Volume& volume, double cell_size_m, float min_weight) {
  DemFromVolumeConfig config;
  config.cell_size_m = cell_size_m;
  config.min_weight = min_weight;
  return DemFromVolume(volume, config);
}

}  // namespace voxfuse
