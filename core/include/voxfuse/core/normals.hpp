// Surface normals of a point cloud by principal component analysis of each point's neighbourhood.
#pragma once

#include "voxfuse/core/kdtree.hpp"
#include "voxfuse/core/types.hpp"

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace voxfuse {

struct NormalEstimationConfig {
  double radius_m = 0.01;  ///< neighbourhood radius around each point [m] (the point itself included)
  int max_neighbors = 0;   ///< > 0: use only the this many nearest points inside the radius; 0: all of them
  int num_threads = 0;     ///< OpenMP threads, 0 = OpenMP default; results do not depend on it
};

struct NormalEstimationResult {
  /// Surface variation lambda_min / (lambda_0 + lambda_1 + lambda_2) per point, in [0, 1/3]; NaN where invalid.
  std::vector<float> curvature;
  int num_invalid = 0;  ///< points with fewer than 3 neighbours (or a non-finite position): NaN normal
};

/// Principal component analysis of one neighbourhood: the routine every normal and local-plane estimate in
/// voxfuse uses. Failure value: every member NaN (fewer than 3 points, non-finite input, or no eigenvector);
/// callers test `valid()` and treat a failure as "no plane here".
struct LocalPca {
  Eigen::Vector3d normal;       ///< unit eigenvector of the smallest eigenvalue, unoriented (sign arbitrary)
  Eigen::Matrix3d covariance;   ///< covariance of the points about their mean [m^2]
  Eigen::Vector3d eigenvalues;  ///< of the covariance, ascending, clamped at >= 0 [m^2]
  Eigen::Matrix3d axes;         ///< the matching unit eigenvectors as columns (column 0 = normal)
  bool valid() const { return normal.allFinite(); }
};

/// PCA of a given covariance (closed-form 3x3 eigen-decomposition, as PCL's eigen33); the failure value when
/// the covariance is not finite.
LocalPca PcaOfCovariance(const Eigen::Matrix3d& covariance);

/// PCA of points[indices] (offsets summed from `centre`, any point near them, for accuracy far from the
/// origin); the failure value with fewer than 3 indices.
LocalPca PcaOfNeighbours(const std::vector<Eigen::Vector3d>& points, const std::vector<int>& indices,
                         const Eigen::Vector3d& centre);

/// Sets `cloud.normals` (resized to the cloud) to the eigenvector of the smallest eigenvalue of the
/// neighbourhood covariance (centred at the neighbourhood mean, as PCL's NormalEstimation), flipped so
/// that dot(n, viewpoint - p) >= 0. The viewpoint defaults to the translation of `cloud.T_cloud_sensor`,
/// else the origin. Points with fewer than 3 neighbours get a NaN normal and are counted in the result.
/// With max_neighbors = 0 the neighbourhoods come from a uniform grid of cells one radius wide (points sorted by
/// cell, each cell's 27 neighbours gathered once for all its points), not from a kd-tree: the same neighbours,
/// summed in cell order (results agree with the kd-tree overload to rounding), deterministic for any thread count.
/// Each normal is PcaOfNeighbours' (both overloads).
/// @throw voxfuse::Error if radius_m <= 0 or max_neighbors < 0.
NormalEstimationResult EstimateNormals(PointCloud& cloud, const NormalEstimationConfig& config,
                                       const std::optional<Eigen::Vector3d>& viewpoint = std::nullopt);

/// Same, reusing a kd-tree built on exactly `cloud.points`.
NormalEstimationResult EstimateNormals(PointCloud& cloud, const KdTree& tree, const NormalEstimationConfig& config,
                                       const std::optional<Eigen::Vector3d>& viewpoint = std::nullopt);

/// Flips every finite normal n so that dot(n, viewpoint - p) >= 0.
void OrientNormalsTowards(PointCloud& cloud, const Eigen::Vector3d& viewpoint);

}  // namespace voxfuse
