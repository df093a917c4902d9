// Per-point local surface geometry for ICP (private to registration/): PCA normal and the plane-regularised
// covariance GICP uses, from the k nearest neighbours of a point in its own cloud.
#pragma once

#include <voxfuse/core/kdtree.hpp>

#include <Eigen/Core>

#include <vector>

namespace voxfuse::detail {

/// One point's neighbourhood summary. valid = false when fewer than 3 neighbours were found (normal and
/// covariance are then zero and ICP skips the point).
struct LocalPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< unit, unoriented (caller orients)
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();     ///< R diag(eps, 1, 1) R^T with R the PCA axes [m^2 / m^2]
  bool valid = false;
};

/// PCA over the k nearest points of `tree` (built over `points`) within radius_m of p. The covariance is
/// regularised to a plane (Segal et al. 2009): smallest eigenvalue -> plane_epsilon, the other two -> 1.
LocalPlane ComputeLocalPlane(const KdTree& tree, const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& p,
                             int k, double radius_m, double plane_epsilon, std::vector<int>& scratch_indices,
                             std::vector<double>& scratch_sq_dists);

/// Local planes of every point of `points` (tree built over the same points), normals flipped towards
/// `viewpoint`. Parallel over points; each result depends only on its own neighbourhood (deterministic).
std::vector<LocalPlane> ComputeLocalPlanes(const KdTree& tree, const std::vector<Eigen::Vector3d>& points, int k,
                                           double radius_m, double plane_epsilon, const Eigen::Vector3d& viewpoint,
                                           int num_threads);

}  // namespace voxfuse::detail
