// Harris 3D keypoints: response of the second-moment matrix of the normals in a radius, then NMS.
#include "voxfuse/recognition/keypoints.hpp"

#include "keypoint_support.hpp"
#include "voxfuse/core/error.hpp"

#include <Eigen/Eigenvalues>

namespace voxfuse::recognition {

std::vector<int> Harris3D(const PointCloud& cloud, const Harris3DConfig& config) {
  Require(cloud.HasNormals(), "Harris3D: the cloud has no normals (estimate them first)");
  Require(config.radius_m > 0.0, "Harris3D: radius_m must be > 0");
  Require(config.non_max_radius_m >= 0.0, "Harris3D: non_max_radius_m must be >= 0");
  const std::vector<Eigen::Vector3d>& pts = cloud.points;
  const int n = static_cast<int>(pts.size());
  const KdTree tree(pts);
  const int threads = detail::Threads(config.num_threads);

  std::vector<double> response(n, 0.0);
  std::vector<char> candidate(n, 0);
#pragma omp parallel num_threads(threads)
  {
    std::vector<int> idx;
    std::vector<double> sq;
#pragma omp for schedule(dynamic, 256)
    for (int i = 0; i < n; ++i) {
      if (!pts[i].allFinite() || !cloud.normals[i].allFinite()) continue;
      tree.RadiusSearch(pts[i], config.radius_m, idx, sq);
      // C = mean of n n^T: rank 1 on a plane, rank 2 on an edge, rank 3 at a corner. Sign-invariant in n.
      Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
      int used = 0;
      for (int j : idx) {
        const Eigen::Vector3d& nj = cloud.normals[j];
        if (!nj.allFinite()) continue;
        c.noalias() += nj * nj.transpose();
        ++used;
      }
      if (used < config.min_neighbors) continue;
      c /= static_cast<double>(used);
      double r = 0.0;
      if (config.response == Harris3DResponse::kHarris) {
        // PCL's HarrisKeypoint3D adds k so that the unit-normal trace (= 1) cancels: r = det(C) for unit normals.
        const double trace = c.trace();
        r = c.determinant() + config.k * (1.0 - trace * trace);
      } else {
        r = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(c, Eigen::EigenvaluesOnly).eigenvalues()[0];
      }
      response[i] = r;
      candidate[i] = r > config.threshold ? 1 : 0;
    }
  }
  return detail::NonMaxSuppression(pts, tree, response, candidate, config.non_max_radius_m, threads);
}

}  // namespace voxfuse::recognition
