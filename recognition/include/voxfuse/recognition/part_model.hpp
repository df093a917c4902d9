// Part models for detection: point clouds with outward normals from a mesh, a simulator shape or a cloud.
#pragma once

#include <voxfuse/core/normals.hpp>
#include <voxfuse/core/types.hpp>
#include <voxfuse/sim/sensors.hpp>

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

struct VirtualScanConfig {
  sim::DepthCameraConfig camera;  ///< the virtual depth camera (set noise_sigma_at_1m_m = 0 for an exact scan)
  /// Camera poses in the part frame; empty = ViewpointsAround(part bounds) with the defaults below.
  std::vector<Pose> T_part_cameras;
  double view_distance_m = 0.8;      ///< default viewpoints: distance from the bounds centre [m]
  /// Default viewpoints: unit directions from the part to the camera; empty = 14 directions (the 6 axis
  /// directions and the 8 cube diagonals), seeing every side of a convex part.
  std::vector<Eigen::Vector3d> view_directions;
  double voxel_m = 0.003;  ///< keep one point per voxel of this edge after merging the views (0 = all) [m]
};

/// Unit-free directions (part to camera) from below and around, never from above: 8 azimuths at 45 degrees
/// below and nearly level, plus straight down. A part seen by cameras under it (the engine's oil filters) is
/// scanned this way so that its hidden faces stay out of its descriptors.
std::vector<Eigen::Vector3d> ViewDirectionsFromBelow();

/// Cameras at `distance_m` from the centre of `bounds` along each direction, looking at the centre.
std::vector<Pose> ViewpointsAround(const Eigen::AlignedBox3d& bounds, double distance_m,
                                   const std::vector<Eigen::Vector3d>& directions);

/// Renders the part (a scene in its own frame, e.g. sim::MakeOilFilterTriplet()) from every camera, back-
/// projects the depth pixels into the part frame and merges them; normals are the exact outward gradient of
/// the scene's signed distance. The cloud is in the part frame, so a detected T_scene_model is T_scene_part.
/// @throw voxfuse::Error when no view sees the part.
PointCloud VirtualScan(const sim::Scene& part, const VirtualScanConfig& config = {});

/// A model given as a cloud: its finite points, with PCA normals (oriented to T_cloud_sensor, else the origin)
/// when it has none.
PointCloud ModelFromCloud(const PointCloud& cloud, const NormalEstimationConfig& normals = {});

}  // namespace voxfuse::recognition
