#include <voxfuse/registration/cloud_kdtree.hpp>

#include <algorithm>
#include <limits>

namespace voxfuse {

CloudKdTree::CloudKdTree(const std::vector<Eigen::Vector3d>& points, int leaf_size)
    : points_(points), leaf_size_(std::max(1, leaf_size)) {
  order_.resize(points_.size());
  for (size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
  nodes_.reserve(2 * points_.size() / static_cast<size_t>(leaf_size_) + 2);
  if (!points_.empty()) Build(0, static_cast<int>(points_.size()), 0);
}

int CloudKdTree::Build(int begin, int end, int depth) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.push_back({});
  Node node;
  node.begin = begin;
  node.end = end;
  if (end - begin > leaf_size_) {
    // Split the widest extent at the median (nth_element with an index tie-break keeps the build deterministic).
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo;
    for (int i = begin; i < end; ++i) {
      lo = lo.cwiseMin(points_[order_[i]]);
      hi = hi.cwiseMax(points_[order_[i]]);
    }
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    const int mid = begin + (end - begin) / 2;
    std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end, [&](int a, int b) {
      const double va = points_[a][axis], vb = points_[b][axis];
      return va < vb || (va == vb && a < b);
    });
    node.axis = axis;
    node.split = points_[order_[mid]][axis];
    node.left = Build(begin, mid, depth + 1);
    node.right = Build(mid, end, depth + 1);
  }
  nodes_[static_cast<size_t>(id)] = node;
  return id;
}

template <typename Visit>
void CloudKdTree::Search(const Eigen::Vector3d& q, double& radius_sq, Visit&& visit) const {
  if (nodes_.empty()) return;
  // Explicit stack of (node, squared distance from q to the node's half-space bound).
  std::pair<int, double> stack[128];
  int top = 0;
  stack[top++] = {0, 0.0};
  while (top > 0) {
    const auto [id, bound_sq] = stack[--top];
    if (bound_sq > radius_sq) continue;
    const Node& node = nodes_[static_cast<size_t>(id)];
    if (node.axis < 0) {
      for (int i = node.begin; i < node.end; ++i) {
        const int p = order_[static_cast<size_t>(i)];
        const double d2 = (points_[static_cast<size_t>(p)] - q).squaredNorm();
        if (d2 <= radius_sq) visit(p, d2);
      }
      continue;
    }
    const double diff = q[node.axis] - node.split;
    const int near = diff < 0 ? node.left : node.right;
    const int far = diff < 0 ? node.right : node.left;
    stack[top++] = {far, std::max(bound_sq, diff * diff)};  // visited after the near side
    stack[top++] = {near, bound_sq};
  }
}

std::pair<int, double> CloudKdTree::Nearest(const Eigen::Vector3d& query, double max_distance_m) const {
  double radius_sq = max_distance_m * max_distance_m;
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  Search(query, radius_sq, [&](int p, double d2) {
    if (d2 < best_d2 || (d2 == best_d2 && p < best)) {
      best = p;
      best_d2 = d2;
      radius_sq = d2;
    }
  });
  return {best, best_d2};
}

std::vector<std::pair<int, double>> CloudKdTree::KNearest(const Eigen::Vector3d& query, int k,
                                                          double max_distance_m) const {
  std::vector<std::pair<int, double>> best;  // sorted by (d2, index), at most k
  if (k <= 0) return best;
  best.reserve(static_cast<size_t>(k) + 1);
  double radius_sq = max_distance_m * max_distance_m;
  auto less = [](const std::pair<int, double>& a, const std::pair<int, double>& b) {
    return a.second < b.second || (a.second == b.second && a.first < b.first);
  };
  Search(query, radius_sq, [&](int p, double d2) {
    const std::pair<int, double> item{p, d2};
    if (static_cast<int>(best.size()) == k && !less(item, best.back())) return;
    best.insert(std::upper_bound(best.begin(), best.end(), item, less), item);
    if (static_cast<int>(best.size()) > k) best.pop_back();
    if (static_cast<int>(best.size()) == k) radius_sq = best.back().second;
  });
  return best;
}

}  // namespace voxfuse
