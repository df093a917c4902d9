// Exact SDF and ray intersection of the analytic primitives (boxes, spheres, cylinders, capsules, planes).
#include <voxfuse/core/error.hpp>
#include <voxfuse/sim/shapes.hpp>

#include "ray_math.hpp"

#include <algorithm>
#include <cmath>

namespace voxfuse::sim {

using detail::ClosestHit;
using detail::kInf;

namespace {

// Relative slack when checking that a candidate hit lies on the bounded part of a surface, so that rays
// through an edge are not rejected by both adjacent faces because of rounding.
constexpr double kEdgeSlack = 1e-12;

Eigen::Vector3d UnitAxis(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* length, const char* what) {
  *length = (b - a).norm();
  Require(*length > 0.0 && std::isfinite(*length), std::string(what) + ": end points must differ and be finite");
  return (b - a) / *length;
}

}  // namespace

// ---------------------------------------------------------------------------------------------- Box
Box::Box(const Pose& T_world_box, const Eigen::Vector3d& half_extents_m)
    : T_box_world_(T_world_box.inverse()), half_(half_extents_m) {
  Require((half_.array() > 0.0).all() && half_.allFinite(), "Box: half extents must be positive");
  const Eigen::Vector3d extent = T_world_box.linear().cwiseAbs() * half_;
  bounds_ = Eigen::AlignedBox3d(T_world_box.translation() - extent, T_world_box.translation() + extent);
}

double Box::SignedDistance(const Eigen::Vector3d& p_world) const {
  const Eigen::Vector3d q = (T_box_world_ * p_world).cwiseAbs() - half_;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

double Box::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min, double t_max) const {
  const Eigen::Vector3d o = T_box_world_ * origin;
  const Eigen::Vector3d d = T_box_world_.linear() * dir;
  double t_enter, t_exit;
  if (!detail::RaySlab(o, d, -half_, half_, &t_enter, &t_exit)) return -1.0;
  ClosestHit hit{t_min, kInf};
  hit.Offer(t_enter);
  hit.Offer(t_exit);  // from inside the box the exit is the crossing
  return hit.Result(t_max);
}

Eigen::AlignedBox3d Box::Bounds() const { return bounds_; }

// ------------------------------------------------------------------------------------------- Sphere
Sphere::Sphere(const Eigen::Vector3d& centre_world, double radius_m) : centre_(centre_world), radius_(radius_m) {
  Require(radius_ > 0.0 && std::isfinite(radius_), "Sphere: radius must be positive");
}

double Sphere::SignedDistance(const Eigen::Vector3d& p_world) const { return (p_world - centre_).norm() - radius_; }

double Sphere::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min, double t_max) const {
  const Eigen::Vector3d oc = origin - centre_;
  double t0, t1;
  if (!detail::SolveQuadratic(1.0, oc.dot(dir), oc.squaredNorm() - radius_ * radius_, &t0, &t1)) return -1.0;
  ClosestHit hit{t_min, kInf};
  hit.Offer(t0);
  hit.Offer(t1);
  return hit.Result(t_max);
}

Eigen::AlignedBox3d Sphere::Bounds() const {
  return Eigen::AlignedBox3d(centre_.array() - radius_, centre_.array() + radius_);
}

// ----------------------------------------------------------------------------------------- Cylinder
Cylinder::Cylinder(const Eigen::Vector3d& end_a_world, const Eigen::Vector3d& end_b_world, double radius_m)
    : centre_(0.5 * (end_a_world + end_b_world)), radius_(radius_m) {
  double length;
  axis_ = UnitAxis(end_a_world, end_b_world, &length, "Cylinder");
  half_length_ = 0.5 * length;
  Require(radius_ > 0.0 && std::isfinite(radius_), "Cylinder: radius must be positive");
}

double Cylinder::SignedDistance(const Eigen::Vector3d& p_world) const {
  const Eigen::Vector3d v = p_world - centre_;
  const double z = v.dot(axis_);
  const Eigen::Vector2d q((v - z * axis_).norm() - radius_, std::abs(z) - half_length_);
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

double Cylinder::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                           double t_max) const {
  const Eigen::Vector3d oc = origin - centre_;
  const double oz = oc.dot(axis_), dz = dir.dot(axis_);
  const Eigen::Vector3d o_perp = oc - oz * axis_, d_perp = dir - dz * axis_;
  const double r2 = radius_ * radius_;
  ClosestHit hit{t_min, kInf};
  double t0, t1;
  if (detail::SolveQuadratic(d_perp.squaredNorm(), o_perp.dot(d_perp), o_perp.squaredNorm() - r2, &t0, &t1)) {
    for (double t : {t0, t1}) {
      if (std::abs(oz + t * dz) <= half_length_ * (1.0 + kEdgeSlack)) hit.Offer(t);
    }
  }
  if (dz != 0.0) {
    for (double cap : {-half_length_, half_length_}) {
      const double t = (cap - oz) / dz;
      if ((o_perp + t * d_perp).squaredNorm() <= r2 * (1.0 + kEdgeSlack)) hit.Offer(t);
    }
  }
  return hit.Result(t_max);
}

Eigen::AlignedBox3d Cylinder::Bounds() const {
  // Exact box of a capped cylinder: |a_i| h + r sqrt(1 - a_i^2) per axis.
  const Eigen::Vector3d a2 = axis_.cwiseAbs2();
  const Eigen::Vector3d extent =
      half_length_ * axis_.cwiseAbs() + radius_ * (Eigen::Vector3d::Ones() - a2).cwiseMax(0.0).cwiseSqrt();
  return Eigen::AlignedBox3d(centre_ - extent, centre_ + extent);
}

// ------------------------------------------------------------------------------------------ Capsule
Capsule::Capsule(const Eigen::Vector3d& a_world, const Eigen::Vector3d& b_world, double radius_m)
    : a_(a_world), radius_(radius_m) {
  axis_ = UnitAxis(a_world, b_world, &length_, "Capsule");
  Require(radius_ > 0.0 && std::isfinite(radius_), "Capsule: radius must be positive");
}

double Capsule::SignedDistance(const Eigen::Vector3d& p_world) const {
  const double s = std::clamp((p_world - a_).dot(axis_), 0.0, length_);
  return (p_world - (a_ + s * axis_)).norm() - radius_;
}

double Capsule::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min, double t_max) const {
  // Surface = cylinder side over 0 <= s <= L, sphere at a where s <= 0, sphere at b where s >= L.
  const Eigen::Vector3d oa = origin - a_;
  const double os = oa.dot(axis_), ds = dir.dot(axis_);
  const Eigen::Vector3d o_perp = oa - os * axis_, d_perp = dir - ds * axis_;
  const double r2 = radius_ * radius_;
  const double slack = kEdgeSlack * std::max(length_, radius_);
  ClosestHit hit{t_min, kInf};
  double t0, t1;
  if (detail::SolveQuadratic(d_perp.squaredNorm(), o_perp.dot(d_perp), o_perp.squaredNorm() - r2, &t0, &t1)) {
    for (double t : {t0, t1}) {
      const double s = os + t * ds;
      if (s >= -slack && s <= length_ + slack) hit.Offer(t);
    }
  }
  for (int end = 0; end < 2; ++end) {
    const double s_end = end == 0 ? 0.0 : length_;
    const Eigen::Vector3d oc = oa - s_end * axis_;
    if (!detail::SolveQuadratic(1.0, oc.dot(dir), oc.squaredNorm() - r2, &t0, &t1)) continue;
    for (double t : {t0, t1}) {
      const double s = os + t * ds;
      if (end == 0 ? s <= slack : s >= length_ - slack) hit.Offer(t);
    }
  }
  return hit.Result(t_max);
}

Eigen::AlignedBox3d Capsule::Bounds() const {
  const Eigen::Vector3d b = a_ + length_ * axis_;
  return Eigen::AlignedBox3d(a_.cwiseMin(b).array() - radius_, a_.cwiseMax(b).array() + radius_);
}

// ---------------------------------------------------------------------------------------- HalfSpace
HalfSpace::HalfSpace(const Eigen::Vector3d& normal, double offset_m) : offset_(offset_m) {
  const double n = normal.norm();
  Require(n > 0.0 && std::isfinite(n) && std::isfinite(offset_m), "HalfSpace: normal must be non-zero");
  normal_ = normal / n;
}

double HalfSpace::SignedDistance(const Eigen::Vector3d& p_world) const { return normal_.dot(p_world) - offset_; }

double HalfSpace::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                            double t_max) const {
  const double dn = normal_.dot(dir);
  if (dn == 0.0) return -1.0;
  ClosestHit hit{t_min, kInf};
  hit.Offer((offset_ - normal_.dot(origin)) / dn);
  return hit.Result(t_max);
}

Eigen::AlignedBox3d HalfSpace::Bounds() const {
  // The surface is a plane: bounded only along an axis it is perpendicular to.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(-kInf), hi = Eigen::Vector3d::Constant(kInf);
  for (int i = 0; i < 3; ++i) {
    if (std::abs(normal_[i]) == 1.0) lo[i] = hi[i] = offset_ * normal_[i];
  }
  return Eigen::AlignedBox3d(lo, hi);
}

}  // namespace voxfuse::sim
