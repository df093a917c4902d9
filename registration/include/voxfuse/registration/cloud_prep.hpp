// Cloud preparation for ICP: voxel-grid downsampling and PCA normals oriented to the viewpoint.
#pragma once

#include <voxfuse/core/kdtree.hpp>
#include <voxfuse/core/types.hpp>

namespace voxfuse {

/// One point per occupied voxel of edge voxel_m: the centroid of its points (normals summed and renormalised,
/// colours averaged). Output order: sorted by voxel key, so deterministic. T_cloud_sensor is kept.
/// @throw voxfuse::Error if voxel_m is not positive.
PointCloud VoxelDownsample(const PointCloud& cloud, double voxel_m);

/// The points at least min_range_m from the cloud's sensor (translation of T_cloud_sensor, else the origin), in
/// order, with their normals and colours. Spinning lidars see the vehicle that carries them: those returns move
/// with the sensor and pull ICP towards the identity. T_cloud_sensor is kept.
/// @throw voxfuse::Error if min_range_m is negative or not finite.
PointCloud CropNearSensor(const PointCloud& cloud, double min_range_m);

struct RegistrationNormalsConfig {
  int k_neighbors = 16;          ///< PCA over this many nearest neighbours (the point itself included)
  double max_radius_m = 1.0;     ///< ignore neighbours farther than this [m]
  int num_threads = 0;           ///< 0 = OpenMP default
};

/// Unit normals by PCA (smallest-eigenvalue eigenvector of the neighbourhood covariance), flipped to face the
/// viewpoint: the translation of cloud.T_cloud_sensor, else the origin. Points with fewer than 3 neighbours get
/// a zero normal (ICP point-to-plane then skips them).
std::vector<Eigen::Vector3d> EstimateRegistrationNormals(const PointCloud& cloud,
                                                         const RegistrationNormalsConfig& config = {});

/// Unoriented PCA normal at p from its k nearest points of `tree` (built over `points`) within radius_m (zero
/// with fewer than 3).
Eigen::Vector3d PcaNormal(const KdTree& tree, const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& p,
                          int k, double radius_m);

}  // namespace voxfuse
