// Scene: a union of shapes with bounding-box culling for rays; visible-surface sampling for coverage checks.
#include <voxfuse/core/error.hpp>
#include <voxfuse/sim/scene.hpp>

#include "ray_math.hpp"

#include <algorithm>
#include <cmath>

namespace voxfuse::sim {

void Scene::Add(std::shared_ptr<const Shape> shape) {
  Require(shape != nullptr, "Scene::Add: shape is null");
  bounds_.push_back(shape->Bounds());
  shapes_.push_back(std::move(shape));
}

double Scene::SignedDistance(const Eigen::Vector3d& p_world) const {
  double best = detail::kInf;
  for (const auto& shape : shapes_) best = std::min(best, shape->SignedDistance(p_world));
  return best;
}

double Scene::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_max) const {
  double best = t_max;
  bool hit = false;
  for (size_t i = 0; i < shapes_.size(); ++i) {
    double t_enter, t_exit;
    if (!detail::RaySlab(origin, dir, bounds_[i].min(), bounds_[i].max(), &t_enter, &t_exit)) continue;
    if (t_exit <= 0.0 || t_enter >= best) continue;
    const double t = shapes_[i]->Intersect(origin, dir, 0.0, best);
    if (t > 0.0 && t < best) {
      best = t;
      hit = true;
    }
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
