// Part models for detection: point clouds with outward normals from a mesh or a cloud (a virtual scan of a
// simulator part is sim::VirtualScan, voxfuse/sim/part_scan.hpp).
#pragma once

#include <voxfuse/core/normals.hpp>
#include <voxfuse/core/types.hpp>

#include <cstdint>
#include <vector>

namespace voxfuse::recognition {

struct MeshSamplingConfig {
  /// Mean spacing of the samples [m]: the count is total area / spacing^2 (before the cap below).
  double spacing_m = 0.003;
  size_t max_points = 500000;  ///< cap on the sample count
  std::uint32_t seed = 0;      ///< same seed, same samples
};

/// Uniform, area-weighted random samples on the triangles (triangle chosen with probability proportional to
/// its area, then a uniform barycentric point). Normal = the triangle's normal by its winding (counter-
/// clockwise seen from outside = outward), or the interpolated vertex normals when the mesh has them.
/// Degenerate triangles are ignored. @throw voxfuse::Error when the mesh has no area, an index is out of
/// range, or spacing_m is not positive.
PointCloud SampleMeshSurface(const TriangleMesh& mesh, const MeshSamplingConfig& config = {});

/// One point per voxel of edge voxel_m [m] (the point UniformSampling keeps), with its normal; 0 = all points.
/// Thins a dense model, e.g. a merged virtual scan, to the scene's resolution.
/// @throw voxfuse::Error when voxel_m is negative or not finite.
PointCloud UniformSubsample(const PointCloud& cloud, double voxel_m);

/// A model given as a cloud: its finite points, with PCA normals (oriented to T_cloud_sensor, else the origin)
/// when it has none.
PointCloud ModelFromCloud(const PointCloud& cloud, const NormalEstimationConfig& normals = {});

}  // namespace voxfuse::recognition
