#include <voxfuse/recognition/grouping.hpp>

#include <voxfuse/core/error.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace voxfuse::recognition {

std::vector<CorrespondenceGroup> GroupGeometricConsistency(const std::vector<Eigen::Vector3d>& model_points,
                                                           const std::vector<Eigen::Vector3d>& scene_points,
                                                           const std::vector<Correspondence>& correspondences,
                                                           const GroupingConfig& config) {
  Require(config.consensus_epsilon_m > 0.0, "GroupGeometricConsistency: consensus_epsilon_m must be positive");
  for (const auto& c : correspondences)
    Require(c.model_index < model_points.size() && c.scene_index < scene_points.size(),
            "GroupGeometricConsistency: correspondence index out of range");
  const size_t n = correspondences.size();
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return correspondences[a].squared_distance < correspondences[b].squared_distance;
  });

  const double eps = config.consensus_epsilon_m;
  const double min_pair2 = config.min_pair_distance_m * config.min_pair_distance_m;
  std::vector<char> used(n, 0);
  std::vector<CorrespondenceGroup> groups;
  std::vector<size_t> members;
  for (size_t oi = 0; oi < n; ++oi) {
    const size_t seed = order[oi];
    if (used[seed]) continue;
    members.assign(1, seed);
    for (size_t oj = 0; oj < n; ++oj) {
      const size_t cand = order[oj];
      if (cand == seed || used[cand]) continue;
      const Eigen::Vector3d& mc = model_points[correspondences[cand].model_index];
      const Eigen::Vector3d& sc = scene_points[correspondences[cand].scene_index];
      bool consistent = true;
      for (size_t k : members) {
        const auto& ck = correspondences[k];
        if (ck.model_index == correspondences[cand].model_index ||
            ck.scene_index == correspondences[cand].scene_index) {
          consistent = false;
          break;
        }
        const double dm2 = (model_points[ck.model_index] - mc).squaredNorm();
        if (dm2 < min_pair2) continue;
        const double dm = std::sqrt(dm2);
        const double ds = (scene_points[ck.scene_index] - sc).norm();
        if (std::abs(dm - ds) >= eps) {
          consistent = false;
          break;
        }
      }
      if (consistent) members.push_back(cand);
    }
    if (members.size() >= config.min_group_size) {
      for (size_t k : members) used[k] = 1;
      groups.push_back({members});
    }
  }
  return groups;
}

}  // namespace voxfuse::recognition
