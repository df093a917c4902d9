// Per-point local surface geometry for ICP (private to registration/): the PCA normal of core's PcaOfNeighbours
// and the plane-regularised covariance GICP uses, from the k nearest neighbours of a point in its own cloud.
#pragma once

#include <voxfuse/core/kdtree.hpp>

#include <Eigen/Core>

#include <vector>

namespace voxfuse::detail {

/// One point's neighbourhood summary. valid = false when PCA failed (fewer than 3 neighbours): ICP then has no
/// plane there and skips the point; normal and covariance are then unused.
struct LocalPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< unit; oriented by the caller
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();     ///< R diag(eps, 1, 1) R^T with R the PCA axes [m^2 / m^2]
  bool valid = false;
};

/// The plane of a given unit normal n (squared norm < 0.5 or NaN: no plane): covariance I - (1 - eps) n n^T.
LocalPlane PlaneFromNormal(const Eigen::Vector3d& n, double plane_epsilon);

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
