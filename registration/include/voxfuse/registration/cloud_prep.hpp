// Cloud preparation for ICP: voxel-grid downsampling and cropping of the returns near the sensor.
#pragma once

#include <voxfuse/core/types.hpp>

namespace voxfuse {

/// One point per occupied voxel of edge voxel_m: the centroid of its points (normals summed and renormalised,
/// colours averaged). Output order: sorted by voxel key (x, then y, then z), so deterministic. With
/// min_range_m > 0 the points closer than it to the sensor are left out first, in the same pass (the result equals
/// VoxelDownsample(CropNearSensor(cloud, min_range_m), voxel_m)). T_cloud_sensor is kept.
/// @throw voxfuse::Error if voxel_m is not positive or min_range_m is negative / not finite.
PointCloud VoxelDownsample(const PointCloud& cloud, double voxel_m, double min_range_m = 0.0);

/// The points at least min_range_m from the cloud's sensor (translation of T_cloud_sensor, else the origin), in
/// order, with their normals and colours. Spinning lidars see the vehicle that carries them: those returns move
/// with the sensor and pull ICP towards the identity. T_cloud_sensor is kept.
/// @throw voxfuse::Error if min_range_m is negative or not finite.
PointCloud CropNearSensor(const PointCloud& cloud, double min_range_m);

}  // namespace voxfuse
