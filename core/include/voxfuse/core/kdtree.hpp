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
  /// Bounded k-nearest: the min(k, #within) nearest points p with |p - q| <= max_distance_m, sorted by ascending
  /// distance (ties by index). The bound prunes the search, so it is much cheaper than Knn + filtering when the
  /// bound is small. Clears both outputs first; a negative or NaN bound finds nothing.
  void Knn(const Eigen::Vector3d& q, int k, double max_distance_m, std::vector<int>& indices,
           std::vector<double>& sq_dists_m2) const;

  /// Index of the nearest point (lowest index among equidistant ones), or -1 when the tree is empty.
  /// `sq_dist_m2` (optional) receives its squared distance [m^2], infinity when none.
  int Nearest(const Eigen::Vector3d& q, double* sq_dist_m2 = nullptr) const;
  /// Bounded nearest: as above among the points with |p - q| <= max_distance_m only (-1 and infinity when none).
  /// The bound prunes the search (this is the fast query for ICP correspondences).
  int Nearest(const Eigen::Vector3d& q, double max_distance_m, double* sq_dist_m2) const;
  /// Bounded nearest, warm-started: `near_index` (an index into the constructor's points, e.g. the previous
  /// match of a point that moved a little; -1 = none) bounds the search by its distance to q, which prunes most
  /// of it without changing the answer.
  int Nearest(const Eigen::Vector3d& q, double max_distance_m, int near_index, double* sq_dist_m2) const;

 private:
  struct Node {
    // Leaf: [begin, end) range of tree_points_; inner: split dimension/value and children.
    int begin = 0;
    int end = 0;
    int left = -1;  ///< child index in nodes_, -1 for a leaf
    int right = -1;
    int split_dim = 0;
    double split_value = 0.0;
  };

  int Build(int begin, int end, int leaf_size);
  /// The one traversal behind every query: depth-first, nearer child first, a child skipped when the squared
  /// distance from q to its cell (accumulated per axis) exceeds `bound_sq`. Calls visit(original_index, d2) for
  /// each point with d2 <= bound_sq; the visitor may shrink `bound_sq` (nearest / k-nearest) to prune the rest.
  template <typename Visit>
  void Search(const Eigen::Vector3d& q, double& bound_sq, Visit&& visit) const;
  template <typename Visit>
  void SearchNode(int id, const Eigen::Vector3d& q, double node_sq_dist, Eigen::Vector3d& offset, double& bound_sq,
                  Visit& visit) const;

  std::vector<Eigen::Vector3d> tree_points_;  ///< points in tree (leaf) order
  std::vector<int> original_index_;           ///< tree order -> index in the constructor's vector
  std::vector<int> tree_position_;            ///< index in the constructor's vector -> tree order (-1: not finite)
  std::vector<Node> nodes_;                   ///< nodes_[0] is the root
};

}  // namespace voxfuse
