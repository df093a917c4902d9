// Internal helpers for the shapes: ray/box slabs, stable quadratics, and candidate hit selection.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <limits>

namespace voxfuse::sim::detail {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Parametric interval [t_enter, t_exit] of a ray inside an axis-aligned box; false when it misses.
/// Axis-parallel rays are handled without dividing by zero; infinite boxes are fine.
inline bool RaySlab(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& lo,
                    const Eigen::Vector3d& hi, double* t_enter, double* t_exit) {
  double t0 = -kInf, t1 = kInf;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) {
      if (o[i] < lo[i] || o[i] > hi[i]) return false;
      continue;
    }
    const double inv = 1.0 / d[i];
    double a = (lo[i] - o[i]) * inv, b = (hi[i] - o[i]) * inv;
    if (a > b) std::swap(a, b);
    if (a > t0) t0 = a;
    if (b < t1) t1 = b;
    if (t0 > t1) return false;
  }
  *t_enter = t0;
  *t_exit = t1;
  return true;
}

/// Real roots of a t^2 + 2 b t + c = 0 (a > 0) in ascending order, computed without cancellation.
inline bool SolveQuadratic(double a, double b, double c, double* r0, double* r1) {
  const double disc = b * b - a * c;
  if (disc < 0.0 || a <= 0.0) return false;
  const double q = -(b + std::copysign(std::sqrt(disc), b));
  if (q == 0.0) {  // b == 0 and c == 0: double root at 0
    *r0 = *r1 = 0.0;
    return true;
  }
  double x0 = q / a, x1 = c / q;
  if (x0 > x1) std::swap(x0, x1);
  *r0 = x0;
  *r1 = x1;
  return true;
}

/// Keeps the smallest candidate t in (t_min, best).
struct ClosestHit {
  double t_min;
  double best;
  void Offer(double t) {
    if (t > t_min && t < best) best = t;
  }
  double Result(double t_max) const { return best < t_max ? best : -1.0; }
};

}  // namespace voxfuse::sim::detail
