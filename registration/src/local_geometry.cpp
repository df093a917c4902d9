#include "local_geometry.hpp"
#include <voxfuse/core/parallel.hpp>

#include <Eigen/Eigenvalues>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace voxfuse::detail {

LocalPlane ComputeLocalPlane(const KdTree& tree, const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& p,
                             int k, double radius_m, double plane_epsilon, std::vector<int>& indices,
                             std::vector<double>& sq_dists) {
  LocalPlane out;
  tree.Knn(p, k, radius_m, indices, sq_dists);
  if (indices.size() < 3) return out;
  // Centre on the query point first (it is inside its neighbourhood) for a well-conditioned sum.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_sq = Eigen::Matrix3d::Zero();
  for (int j : indices) {
    const Eigen::Vector3d d = points[static_cast<size_t>(j)] - p;
    sum += d;
    sum_sq.noalias() += d * d.transpose();
  }
  const double n = static_cast<double>(indices.size());
  const Eigen::Vector3d mean = sum / n;
  const Eigen::Matrix3d cov = sum_sq / n - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(cov);
  const Eigen::Matrix3d axes = eig.eigenvectors();
  const Eigen::Vector3d normal = axes.col(0);
  if (!normal.allFinite() || normal.norm() < 0.5) return out;
  out.normal = normal.normalized();
  out.cov = axes * Eigen::Vector3d(plane_epsilon, 1.0, 1.0).asDiagonal() * axes.transpose();
  out.valid = true;
  return out;
}

std::vector<LocalPlane> ComputeLocalPlanes(const KdTree& tree, const std::vector<Eigen::Vector3d>& points, int k,
                                           double radius_m, double plane_epsilon, const Eigen::Vector3d& viewpoint,
                                           int num_threads) {
  std::vector<LocalPlane> planes(points.size());
#ifdef _OPENMP
  const int threads = ThreadCount(num_threads);
#pragma omp parallel num_threads(threads) if (threads > 1)
#endif
  {
    std::vector<int> indices;
    std::vector<double> sq_dists;
#ifdef _OPENMP
#pragma omp for schedule(dynamic, 512)
#endif
    for (long i = 0; i < static_cast<long>(points.size()); ++i) {
      const Eigen::Vector3d& p = points[static_cast<size_t>(i)];
      LocalPlane lp = ComputeLocalPlane(tree, points, p, k, radius_m, plane_epsilon, indices, sq_dists);
      if (lp.valid && lp.normal.dot(viewpoint - p) < 0.0) lp.normal = -lp.normal;
      planes[static_cast<size_t>(i)] = lp;
    }
  }
  return planes;
}

}  // namespace voxfuse::detail
