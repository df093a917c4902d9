// A static 3D kd-tree over a point set for the ICP correspondence search and normal estimation.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <utility>
#include <vector>

namespace voxfuse {

/// Built once over a copy of the points; queries are const and thread-safe. Deterministic: ties in distance
/// resolve to the smaller point index.
class CloudKdTree {
 public:
  explicit CloudKdTree(const std::vector<Eigen::Vector3d>& points, int leaf_size = 12);

  /// Index of the nearest point within max_distance_m and its squared distance, or {-1, inf}.
  std::pair<int, double> Nearest(const Eigen::Vector3d& query, double max_distance_m) const;

  /// Up to k nearest points (index, squared distance) within max_distance_m, closest first.
  std::vector<std::pair<int, double>> KNearest(const Eigen::Vector3d& query, int k, double max_distance_m) const;

  size_t size() const { return points_.size(); }
  const Eigen::Vector3d& point(int i) const { return points_[static_cast<size_t>(i)]; }

 private:
  struct Node {
    int begin = 0, end = 0;      ///< range in order_ (leaves)
    int left = -1, right = -1;   ///< children (inner nodes)
    int axis = -1;               ///< split axis, -1 for a leaf
    double split = 0.0;
  };
  int Build(int begin, int end, int depth);
  template <typename Visit>
  void Search(const Eigen::Vector3d& q, double& radius_sq, Visit&& visit) const;

  std::vector<Eigen::Vector3d> points_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
  int leaf_size_;
};

}  // namespace voxfuse
