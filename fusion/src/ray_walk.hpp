// Internal: exact traversal of the grid cells a ray segment crosses (Amanatides & Woo 1987).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <limits>

namespace voxfuse::fusion_detail {

/// Calls visit(cx, cy, cz) for every cell of edge `cell` crossed by q(t) = q0 + t * dq, t in [t0, t1], in
/// order of t. Cell c covers [c * cell, (c + 1) * cell) on each axis. `visit` returns false to stop early.
template <typename Scalar, typename Visit>
void WalkCells(const Eigen::Matrix<Scalar, 3, 1>& q0, const Eigen::Matrix<Scalar, 3, 1>& dq, Scalar t0, Scalar t1,
               Scalar cell, Visit&& visit) {
  if (!(t1 >= t0)) return;
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  int c[3], step[3];
  Scalar t_max[3], t_delta[3];
  for (int k = 0; k < 3; ++k) {
    const Scalar p = q0[k] + t0 * dq[k];
    c[k] = static_cast<int>(std::floor(p / cell));
    if (dq[k] > 0) {
      step[k] = 1, t_max[k] = t0 + ((c[k] + 1) * cell - p) / dq[k], t_delta[k] = cell / dq[k];
    } else if (dq[k] < 0) {
      step[k] = -1, t_max[k] = t0 + (c[k] * cell - p) / dq[k], t_delta[k] = -cell / dq[k];
    } else {
      step[k] = 0, t_max[k] = inf, t_delta[k] = inf;
    }
  }
  for (int guard = 0; guard < 1 << 20; ++guard) {
    if (!visit(c[0], c[1], c[2])) return;
    const int k = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    if (t_max[k] > t1) return;
    c[k] += step[k];
    t_max[k] += t_delta[k];
  }
}

/// Parameter interval where q0 + t * dq lies inside the box [lo, hi) on every axis, intersected with [t0, t1];
/// returns false when empty.
template <typename Scalar>
bool ClipToBox(const Eigen::Matrix<Scalar, 3, 1>& q0, const Eigen::Matrix<Scalar, 3, 1>& dq, Scalar lo, Scalar hi,
               Scalar& t0, Scalar& t1) {
  for (int k = 0; k < 3; ++k) {
    if (dq[k] == 0) {
      if (q0[k] < lo || q0[k] >= hi) return false;
      continue;
    }
    Scalar a = (lo - q0[k]) / dq[k], b = (hi - q0[k]) / dq[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a), t1 = std::min(t1, b);
  }
  return t0 <= t1;
}

}  // namespace voxfuse::fusion_detail
