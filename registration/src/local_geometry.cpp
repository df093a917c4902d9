#include "local_geometry.hpp"

#include <voxfuse/core/normals.hpp>
#include <voxfuse/core/parallel.hpp>

namespace voxfuse::detail {

LocalPlane PlaneFromNormal(const Eigen::Vector3d& n, double plane_epsilon) {
  LocalPlane lp;
  if (!(n.squaredNorm() >= 0.5)) return lp;  // zero or NaN: no plane
  lp.normal = n.normalized();
  lp.cov = Eigen::Matrix3d::Identity() - (1.0 - plane_epsilon) * lp.normal * lp.normal.transpose();
  lp.valid = true;
  return lp;
}

LocalPlane ComputeLocalPlane(const KdTree& tree, const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& p,
                             int k, double radius_m, double plane_epsilon, std::vector<int>& indices,
                             std::vector<double>& sq_dists) {
  LocalPlane out;
  tree.Knn(p, k, radius_m, indices, sq_dists);
  const LocalPca pca = PcaOfNeighbours(points, indices, p);  // p is inside its neighbourhood: a good centre
  if (!pca.valid()) return out;
  out.normal = pca.normal;
  out.cov = pca.axes * Eigen::Vector3d(plane_epsilon, 1.0, 1.0).asDiagonal() * pca.axes.transpose();
  out.valid = true;
  return out;
}

std::vector<LocalPlane> ComputeLocalPlanes(const KdTree& tree, const std::vector<Eigen::Vector3d>& points, int k,
                                           double radius_m, double plane_epsilon, const Eigen::Vector3d& viewpoint,
                                           int num_threads) {
  std::vector<LocalPlane> planes(points.size());
  const int threads = ThreadCount(num_threads);
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    std::vector<int> indices;
    std::vector<double> sq_dists;
#pragma omp for schedule(dynamic, 512)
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
