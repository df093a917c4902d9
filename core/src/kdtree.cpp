// Kd-tree: median split on the widest axis of each node's bounding box, points stored contiguously in leaf order.
#include "voxfuse/core/kdtree.hpp"

#include "voxfuse/core/error.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <utility>

namespace voxfuse {
namespace {

struct Candidate {
  double sq_dist;
  int index;
  bool operator<(const Candidate& o) const { return sq_dist < o.sq_dist || (sq_dist == o.sq_dist && index < o.index); }
};

constexpr size_t kSmallK = 32;  ///< Knn keeps up to this many candidates in a sorted array, more in a heap

}  // namespace

KdTree::KdTree(const std::vector<Eigen::Vector3d>& points, int leaf_size) {
  Require(leaf_size >= 1, "KdTree: leaf_size must be >= 1, got " + std::to_string(leaf_size));
  original_index_.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i)
    if (points[i].allFinite()) original_index_.push_back(static_cast<int>(i));
  tree_points_.resize(original_index_.size());
  for (size_t i = 0; i < original_index_.size(); ++i) tree_points_[i] = points[original_index_[i]];
  if (tree_points_.empty()) return;
  nodes_.reserve(2 * (tree_points_.size() / leaf_size + 1));
  Build(0, static_cast<int>(tree_points_.size()), leaf_size);  // permutes tree_points_ and original_index_
  tree_position_.assign(points.size(), -1);
  for (size_t t = 0; t < original_index_.size(); ++t)
    tree_position_[static_cast<size_t>(original_index_[t])] = static_cast<int>(t);
}

int KdTree::Build(int begin, int end, int leaf_size) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  nodes_[id].begin = begin;
  nodes_[id].end = end;
  if (end - begin <= leaf_size) return id;

  // Bounding box of the range.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (int i = begin; i < end; ++i) {
    const Eigen::Vector3d& p = tree_points_[i];
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  int dim = 0;
  (hi - lo).maxCoeff(&dim);
  if (hi[dim] == lo[dim]) return id;  // all points coincide: keep as one leaf

  const int mid = begin + (end - begin) / 2;
  // Partition points and their original indices together; ties broken by index keep the build deterministic.
  std::vector<std::pair<double, int>> keys(end - begin);
  for (int i = begin; i < end; ++i) keys[i - begin] = {tree_points_[i][dim], i};
  std::nth_element(keys.begin(), keys.begin() + (mid - begin), keys.end());
  std::vector<Eigen::Vector3d> pts(end - begin);
  std::vector<int> orig(end - begin);
  for (int i = 0; i < end - begin; ++i) {
    pts[i] = tree_points_[keys[i].second];
    orig[i] = original_index_[keys[i].second];
  }
  std::copy(pts.begin(), pts.end(), tree_points_.begin() + begin);
  std::copy(orig.begin(), orig.end(), original_index_.begin() + begin);

  nodes_[id].split_dim = dim;
  nodes_[id].split_value = tree_points_[mid][dim];
  const int left = Build(begin, mid, leaf_size);
  const int right = Build(mid, end, leaf_size);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

template <typename Visit>
void KdTree::Search(const Eigen::Vector3d& q, double& bound_sq, Visit&& visit) const {
  if (nodes_.empty()) return;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  SearchNode(0, q, 0.0, offset, bound_sq, visit);
}

template <typename Visit>
void KdTree::SearchNode(int id, const Eigen::Vector3d& q, double node_sq_dist, Eigen::Vector3d& offset,
                        double& bound_sq, Visit& visit) const {
  const Node& node = nodes_[static_cast<size_t>(id)];
  if (node.left < 0) {
    for (int i = node.begin; i < node.end; ++i) {
      const double d2 = (tree_points_[static_cast<size_t>(i)] - q).squaredNorm();
      if (d2 <= bound_sq) visit(original_index_[static_cast<size_t>(i)], d2);
    }
    return;
  }
  // Left holds coordinates <= split, right >= split. The far child's distance bound replaces this axis' term of
  // the node's bound (its region lies beyond the split plane), which prunes far more than the plane alone.
  const int dim = node.split_dim;
  const double diff = q[dim] - node.split_value;
  const int near_child = diff < 0.0 ? node.left : node.right;
  const int far_child = diff < 0.0 ? node.right : node.left;
  SearchNode(near_child, q, node_sq_dist, offset, bound_sq, visit);
  const double old = offset[dim];
  const double far_sq_dist = node_sq_dist - old * old + diff * diff;
  // Ties (==) are still visited so the lowest index wins; the 1e-12 slack covers the rounding of the incremental
  // bound, which must never exceed the distance of a point on the cell's boundary.
  if (far_sq_dist * (1.0 - 1e-12) > bound_sq) return;
  offset[dim] = diff;
  SearchNode(far_child, q, far_sq_dist, offset, bound_sq, visit);
  offset[dim] = old;
}

void KdTree::RadiusSearch(const Eigen::Vector3d& q, double radius_m, std::vector<int>& indices,
                          std::vector<double>& sq_dists_m2) const {
  indices.clear();
  sq_dists_m2.clear();
  if (!(radius_m >= 0.0) || !q.allFinite()) return;
  double r2 = radius_m * radius_m;
  std::vector<Candidate> found;
  Search(q, r2, [&](int index, double d2) { found.push_back({d2, index}); });
  std::sort(found.begin(), found.end(), [](const Candidate& a, const Candidate& b) { return a.index < b.index; });
  indices.resize(found.size());
  sq_dists_m2.resize(found.size());
  for (size_t i = 0; i < found.size(); ++i) {
    indices[i] = found[i].index;
    sq_dists_m2[i] = found[i].sq_dist;
  }
}

std::vector<int> KdTree::RadiusSearch(const Eigen::Vector3d& q, double radius_m) const {
  std::vector<int> indices;
  std::vector<double> sq_dists;
  RadiusSearch(q, radius_m, indices, sq_dists);
  return indices;
}

void KdTree::Knn(const Eigen::Vector3d& q, int k, double max_distance_m, std::vector<int>& indices,
                 std::vector<double>& sq_dists_m2) const {
  indices.clear();
  sq_dists_m2.clear();
  if (nodes_.empty() || k <= 0 || !(max_distance_m >= 0.0) || !q.allFinite()) return;
  const size_t kk = static_cast<size_t>(std::min<int>(k, static_cast<int>(tree_points_.size())));
  double bound_sq = max_distance_m * max_distance_m;  // infinity stays infinity (unbounded Knn)
  if (kk <= kSmallK) {
    // Small k (normals, ICP): a sorted array in place beats a heap; the k-th candidate bounds the search.
    Candidate best[kSmallK];
    size_t n = 0;
    Search(q, bound_sq, [&](int index, double d2) {
      const Candidate c{d2, index};
      if (n == kk && !(c < best[n - 1])) return;
      size_t pos = n < kk ? n++ : n - 1;
      while (pos > 0 && c < best[pos - 1]) {
        best[pos] = best[pos - 1];
        --pos;
      }
      best[pos] = c;
      if (n == kk) bound_sq = best[n - 1].sq_dist;
    });
    indices.resize(n);
    sq_dists_m2.resize(n);
    for (size_t i = 0; i < n; ++i) {
      indices[i] = best[i].index;
      sq_dists_m2[i] = best[i].sq_dist;
    }
    return;
  }
  std::vector<Candidate> heap;  // max-heap on (sq_dist, index): heap.front() is the worst kept candidate
  heap.reserve(kk + 1);
  Search(q, bound_sq, [&](int index, double d2) {
    const Candidate c{d2, index};
    if (heap.size() < kk) {
      heap.push_back(c);
      std::push_heap(heap.begin(), heap.end());
    } else if (c < heap.front()) {
      std::pop_heap(heap.begin(), heap.end());
      heap.back() = c;
      std::push_heap(heap.begin(), heap.end());
    } else {
      return;
    }
    if (heap.size() == kk) bound_sq = heap.front().sq_dist;  // <= the initial bound: only visited d2 <= bound
  });
  std::sort_heap(heap.begin(), heap.end());
  indices.resize(heap.size());
  sq_dists_m2.resize(heap.size());
  for (size_t i = 0; i < heap.size(); ++i) {
    indices[i] = heap[i].index;
    sq_dists_m2[i] = heap[i].sq_dist;
  }
}

void KdTree::Knn(const Eigen::Vector3d& q, int k, std::vector<int>& indices, std::vector<double>& sq_dists_m2) const {
  Knn(q, k, std::numeric_limits<double>::infinity(), indices, sq_dists_m2);
}

std::vector<int> KdTree::Knn(const Eigen::Vector3d& q, int k) const {
  std::vector<int> indices;
  std::vector<double> sq_dists;
  Knn(q, k, indices, sq_dists);
  return indices;
}

int KdTree::Nearest(const Eigen::Vector3d& q, double max_distance_m, double* sq_dist_m2) const {
  Candidate best{std::numeric_limits<double>::infinity(), -1};
  if (max_distance_m >= 0.0 && q.allFinite()) {
    double bound_sq = max_distance_m * max_distance_m;
    Search(q, bound_sq, [&](int index, double d2) {
      const Candidate c{d2, index};
      if (best.index < 0 || c < best) {
        best = c;
        bound_sq = d2;
      }
    });
  }
  if (sq_dist_m2) *sq_dist_m2 = best.sq_dist;
  return best.index;
}

int KdTree::Nearest(const Eigen::Vector3d& q, double max_distance_m, int near_index, double* sq_dist_m2) const {
  double bound = max_distance_m;
  if (near_index >= 0 && static_cast<size_t>(near_index) < tree_position_.size() &&
      tree_position_[static_cast<size_t>(near_index)] >= 0 && q.allFinite()) {
    // Widened by a few ulps so that rounding never cuts off the near point itself.
    const Eigen::Vector3d& p = tree_points_[static_cast<size_t>(tree_position_[static_cast<size_t>(near_index)])];
    bound = std::min(bound, (p - q).norm() * (1.0 + 1e-9) + 1e-12);
  }
  return Nearest(q, bound, sq_dist_m2);
}

int KdTree::Nearest(const Eigen::Vector3d& q, double* sq_dist_m2) const {
  return Nearest(q, std::numeric_limits<double>::infinity(), sq_dist_m2);
}

}  // namespace voxfuse
