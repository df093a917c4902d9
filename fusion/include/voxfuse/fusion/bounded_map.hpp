// A bounded map for long-running robots: forget the parts of the volume far from the sensor.
#pragma once

#include <voxfuse/core/volume.hpp>

#include <cstddef>

namespace voxfuse {

struct BoundedMapConfig {
  /// Keep every 8^3 leaf any part of whose box lies within this distance of the sensor position [m]; leaves
  /// entirely beyond it are deleted. Must be finite and positive. The default suits a lidar with a 30 m range.
  double radius_m = 40.0;
};

/// What one eviction did.
struct EvictionStats {
  size_t leaves_evicted = 0;        ///< 8^3 leaves of the TSDF grid deleted
  size_t voxels_evicted = 0;        ///< active (observed) voxels in them
  size_t color_leaves_evicted = 0;  ///< leaves of the colour grid deleted (0 without colour)
  size_t nodes_evicted = 0;         ///< internal tree nodes freed (emptied or entirely beyond the radius)
  size_t leaves_kept = 0;           ///< TSDF leaves left in the volume
};

/// Deletes the leaves of the volume (and of its colour grid, if any) whose box (voxel extents included) lies
/// entirely farther than config.radius_m from sensor_position (world frame [m]), and the internal nodes this
/// empties, so the grid's memory (Volume::MemoryBytes) really drops. Every leaf that is kept is untouched (same
/// voxels, values and active states); evicted space reads as unobserved again. Serial and deterministic.
/// @throw voxfuse::Error naming `radius_m` or `sensor_position` when they are not finite or radius_m <= 0.
EvictionStats EvictBeyondRadius(Volume& volume, const Eigen::Vector3d& sensor_position,
                                const BoundedMapConfig& config = {});

}  // namespace voxfuse
