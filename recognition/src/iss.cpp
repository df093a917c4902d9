// ISS keypoints (Zhong 2009): eigenvalue-ratio pruning of the scatter matrix, then NMS on the smallest eigenvalue.
#include "voxfuse/recognition/keypoints.hpp"

#include "keypoint_support.hpp"
#include "voxfuse/core/error.hpp"

#include <Eigen/Eigenvalues>

namespace voxfuse::recognition {

std::vector<int> Iss(const PointCloud& cloud, const IssConfig& config) {
  Require(config.salient_radius_m > 0.0, "Iss: salient_radius_m must be > 0");
  Require(config.non_max_radius_m >= 0.0, "Iss: non_max_radius_m must be >= 0");
  Require(config.gamma21 > 0.0 && config.gamma32 > 0.0, "Iss: gamma21 and gamma32 must be > 0");
  const std::vector<Eigen::Vector3d>& pts = cloud.points;
  const int n = static_cast<int>(pts.size());
  const KdTree tree(pts);
  const int threads = detail::Threads(config.num_threads);

  // Density weights w_j = 1 / |N(p_j)| compensate uneven sampling (the paper's eq. 1).
  std::vector<double> weight(n, 1.0);
  std::vector<int> count(n, 0);
#pragma omp parallel num_threads(threads)
  {
    std::vector<int> idx;
    std::vector<double> sq;
#pragma omp for schedule(dynamic, 256)
    for (int i = 0; i < n; ++i) {
      if (!pts[i].allFinite()) continue;
      tree.RadiusSearch(pts[i], config.salient_radius_m, idx, sq);
      count[i] = static_cast<int>(idx.size());
      if (config.weighted && !idx.empty()) weight[i] = 1.0 / static_cast<double>(idx.size());
    }
  }

  std::vector<double> lambda3(n, 0.0);
  std::vector<char> candidate(n, 0);
#pragma omp parallel num_threads(threads)
  {
    std::vector<int> idx;
    std::vector<double> sq;
#pragma omp for schedule(dynamic, 256)
    for (int i = 0; i < n; ++i) {
      if (!pts[i].allFinite() || count[i] < config.min_neighbors) continue;
      tree.RadiusSearch(pts[i], config.salient_radius_m, idx, sq);
      // Weighted scatter about p_i (eq. 2).
      Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
      double weight_sum = 0.0;
      for (int j : idx) {
        const Eigen::Vector3d d = pts[j] - pts[i];
        scatter.noalias() += weight[j] * d * d.transpose();
        weight_sum += weight[j];
      }
      if (!(weight_sum > 0.0)) continue;
      scatter /= weight_sum;
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter, Eigen::EigenvaluesOnly);
      const Eigen::Vector3d ev = solver.eigenvalues();  // ascending: l3 <= l2 <= l1
      const double l1 = ev[2], l2 = ev[1], l3 = ev[0];
      if (!(l1 > 0.0) || !(l2 > 0.0) || !(l3 > 0.0)) continue;
      if (l2 / l1 < config.gamma21 && l3 / l2 < config.gamma32) {
        candidate[i] = 1;
        lambda3[i] = l3;
      }
    }
  }
  // Non-maximum suppression also requires min_neighbors inside the suppression radius (as PCL's ISS).
  std::vector<int> kept = detail::NonMaxSuppression(pts, tree, lambda3, candidate, config.non_max_radius_m, threads);
  if (config.non_max_radius_m <= 0.0) return kept;
  std::vector<int> out;
  for (int i : kept)
    if (static_cast<int>(tree.RadiusSearch(pts[i], config.non_max_radius_m).size()) >= config.min_neighbors)
      out.push_back(i);
  return out;
}

}  // namespace voxfuse::recognition
