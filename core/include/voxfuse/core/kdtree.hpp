// Static 3D kd-tree over a point set: radius, k-nearest and nearest-neighbour queries.
#pragma once

#include <Eigen/Core>

#include <vector>

namespace voxfuse {

/// Balanced kd-tree built once by median splits; queries are const and thread-safe.
///
/// Indices returned by every query refer to the `points` vector given to the constructor. Points with a
/// non-finite coordinate are left out of the tree (never returned). Results are deterministic: radius
/// queries are sorted by ascending index, k-nearest queries by ascending distance with ties broken by index.
class KdTree {
 public:
  /// Builds the tree (O(n log n)); `leaf_size` is the maximum number of points per leaf (>= 1).
  /// @throw voxfuse::Error if leaf_size < 1.
  explicit KdTree(const std::vector<Eigen::Vector3d>& points, int leaf_size = 10);

  /// Number of (finite) points in the tree.
  size_t size() const { return tree_points_.size(); }
  bool empty() const { return tree_points_.empty(); }

  /// Indices of all points p with |p - q| <= radius_m, sorted by ascending index.
  std::vector<int> RadiusSearch(const Eigen::Vector3d& q, double radius_m) const;
  /// As above, also filling the squared distances [m^2] (same order as `indices`). Clears both outputs first.
  void RadiusSearch(const Eigen::Vector3d& q, double radius_m, std::vector<int>& indices,
                    std::vector<double>& sq_dists_m2) const;

  /// The min(k, size()) nearest points, sorted by ascending distance (ties by index).
  std::vector<int> Knn(const Eigen::Vector3d& q, int k) const;
  /// As above, also filling the squared distances [m^2]. Clears both outputs first.
  void Knn(const Eigen::Vector3d& q, int k, std::vector<int>& indices, std::vector<double>& sq_dists_m2) const;

  /// Index of the nearest point (lowest index among equidistant ones), or -1 when the tree is empty.
  int Nearest(const Eigen::Vector3d& q, double* sq_dist_m2 = nullptr) const;

 private:
  struct Node {
    // Leaf: [begin, end) range of tree_points_; inner: split dimension/value and children.
    int begin = 0;
    int end = 0;
    int left = -1;   ///< child index in nodes_, -1 for a leaf
    int right = -1;
    int split_dim = 0;
    double split_value = 0.0;
  };

  int Build(int begin, int end, int leaf_size);

  std::vector<Eigen::Vector3d> tree_points_;  ///< points in tree (leaf) order
  std::vector<int> original_index_;           ///< tree order -> index in the constructor's vector
  std::vector<Node> nodes_;                   ///< nodes_[0] is the root
};

}  // namespace voxfuse
