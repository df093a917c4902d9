// Scene: a union of shapes; rays descend a bounding-volume hierarchy; visible-surface sampling.
#include <voxfuse/core/error.hpp>
#include <voxfuse/sim/scene.hpp>

#include "ray_math.hpp"

#include <algorithm>
#include <cmath>

namespace voxfuse::sim {
namespace {

constexpr int kLeafSize = 2;
constexpr int kMaxDepth = 64;

// A ray with its reciprocal direction, for many box tests.
struct PreparedRay {
  Eigen::Vector3d o, d, inv;
  explicit PreparedRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) : o(origin), d(dir) {
    for (int i = 0; i < 3; ++i) inv[i] = dir[i] != 0.0 ? 1.0 / dir[i] : 0.0;
  }
  // Entry t of the box when the ray overlaps it within (0, t_max), else +inf.
  double Enter(const Eigen::AlignedBox3d& box, double t_max) const {
    double t0 = 0.0, t1 = t_max;
    for (int i = 0; i < 3; ++i) {
      if (d[i] == 0.0) {
        if (o[i] < box.min()[i] || o[i] > box.max()[i]) return detail::kInf;
        continue;
      }
      double a = (box.min()[i] - o[i]) * inv[i], b = (box.max()[i] - o[i]) * inv[i];
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
      if (t0 > t1) return detail::kInf;
    }
    return t0;
  }
};

}  // namespace

void Scene::Add(std::shared_ptr<const Shape> shape) {
  Require(shape != nullptr, "Scene::Add: shape is null");
  bounds_.push_back(shape->Bounds());
  shapes_.push_back(std::move(shape));
  Rebuild();
}

void Scene::Rebuild() {
  nodes_.clear();
  order_.clear();
  unbounded_.clear();
  for (int i = 0; i < static_cast<int>(shapes_.size()); ++i) {
    const bool finite = bounds_[i].min().allFinite() && bounds_[i].max().allFinite();
    (finite ? order_ : unbounded_).push_back(i);
  }
  if (!order_.empty()) BuildNode(0, static_cast<int>(order_.size()));
}

int Scene::BuildNode(int first, int count) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Eigen::AlignedBox3d box, centres;
  for (int k = first; k < first + count; ++k) {
    box.extend(bounds_[order_[k]]);
    centres.extend(bounds_[order_[k]].center());
  }
  nodes_[index].box = box;
  if (count <= kLeafSize) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  // Median split along the widest spread of the box centres.
  int axis;
  centres.sizes().maxCoeff(&axis);
  auto begin = order_.begin() + first;
  std::nth_element(begin, begin + count / 2, begin + count,
                   [&](int a, int b) { return bounds_[a].center()[axis] < bounds_[b].center()[axis]; });
  const int left = BuildNode(first, count / 2);
  const int right = BuildNode(first + count / 2, count - count / 2);
  nodes_[index].left = left;
  nodes_[index].right = right;
  return index;
}

double Scene::SignedDistance(const Eigen::Vector3d& p_world) const {
  double best = detail::kInf;
  for (const auto& shape : shapes_) best = std::min(best, shape->SignedDistance(p_world));
  return best;
}

double Scene::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_max) const {
  double best = t_max;
  bool hit = false;
  auto test = [&](int shape) {
    const double t = shapes_[shape]->Intersect(origin, dir, 0.0, best);
    if (t > 0.0 && t < best) {
      best = t;
      hit = true;
    }
  };
  for (int shape : unbounded_) test(shape);
  if (nodes_.empty()) return hit ? best : -1.0;
  const PreparedRay ray(origin, dir);
  if (ray.Enter(nodes_[0].box, best) == detail::kInf) return hit ? best : -1.0;
  int stack[kMaxDepth];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (node.count > 0) {
      for (int k = node.first; k < node.first + node.count; ++k) {
        if (ray.Enter(bounds_[order_[k]], best) < best) test(order_[k]);
      }
      continue;
    }
    // Visit the nearer child first so that `best` shrinks early.
    const double t_left = ray.Enter(nodes_[node.left].box, best);
    const double t_right = ray.Enter(nodes_[node.right].box, best);
    const bool left_first = t_left <= t_right;
    const int near_child = left_first ? node.left : node.right, far_child = left_first ? node.right : node.left;
    const double t_near = std::min(t_left, t_right), t_far = std::max(t_left, t_right);
    if (t_far < best) stack[top++] = far_child;
    if (t_near < best) stack[top++] = near_child;
  }
  return hit ? best : -1.0;
}

Eigen::AlignedBox3d Scene::Bounds() const {
  Eigen::AlignedBox3d box;  // empty
  for (const auto& b : bounds_) box.extend(b);
  return box;
}

std::vector<Eigen::Vector3d> SampleVisibleSurface(const Scene& scene, const PinholeCamera& camera,
                                                  const std::vector<Pose>& T_world_cameras, int stride_px,
                                                  double max_range_m) {
  Require(stride_px >= 1, "SampleVisibleSurface: stride_px must be >= 1");
  Require(max_range_m > 0.0, "SampleVisibleSurface: max_range_m must be positive");
  std::vector<Eigen::Vector3d> points;
  for (const Pose& T_world_camera : T_world_cameras) {
    const Eigen::Vector3d origin = T_world_camera.translation();
    for (int v = 0; v < camera.height; v += stride_px) {
      for (int u = 0; u < camera.width; u += stride_px) {
        const Eigen::Vector3d ray_camera = camera.RayDirection(u, v);  // z = 1
        const double norm = ray_camera.norm();
        const Eigen::Vector3d dir = T_world_camera.linear() * (ray_camera / norm);
        const double t = scene.Intersect(origin, dir, max_range_m * norm);  // depth z <= max_range_m
        if (t > 0.0) points.push_back(origin + t * dir);
      }
    }
  }
  return points;
}

}  // namespace voxfuse::sim
