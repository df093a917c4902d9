// Terrain height field: sum of sinusoids and gaussians, ray-marched with a provably safe step.
#include <voxfuse/core/error.hpp>
#include <voxfuse/sim/shapes.hpp>

#include "ray_math.hpp"

#include <algorithm>
#include <cmath>

namespace voxfuse::sim {

HeightField::HeightField(double half_size_m, double base_m, std::vector<Wave> waves, std::vector<Bump> bumps)
    : half_size_(half_size_m), base_(base_m), waves_(std::move(waves)), bumps_(std::move(bumps)) {
  Require(half_size_ > 0.0 && std::isfinite(half_size_), "HeightField: half size must be positive");
  // Bounds on h, |grad h| (Lipschitz) and the Hessian's spectral norm (curvature), term by term.
  double up = 0.0, down = 0.0;
  lipschitz_ = 0.0;
  curvature_ = 0.0;
  for (const Wave& w : waves_) {
    const double a = std::abs(w.amplitude_m), k = w.wave_vector.norm();
    up += a;
    down += a;
    lipschitz_ += a * k;
    curvature_ += a * k * k;
  }
  for (const Bump& b : bumps_) {
    Require(b.sigma_m > 0.0, "HeightField: bump sigma must be positive");
    (b.height_m > 0.0 ? up : down) += std::abs(b.height_m);
    lipschitz_ += std::abs(b.height_m) / b.sigma_m * std::exp(-0.5);  // max of r/s^2 exp(-r^2/2s^2)
    curvature_ += std::abs(b.height_m) / (b.sigma_m * b.sigma_m);
  }
  min_height_ = base_ - down;
  max_height_ = base_ + up;
  bottom_ = min_height_ - 1.0;
  // Per-cell upper bounds from the Taylor bound about the cell centre c:
  // h(p) <= h(c) + |h_x| a + |h_y| a + curvature / 2 * 2 a^2 for |p - c|_inf <= a (a = half the cell).
  cells_ = std::max(1, static_cast<int>(std::ceil(2.0 * half_size_ / kCellSize)));
  cell_size_ = 2.0 * half_size_ / cells_;
  const double a = 0.5 * cell_size_;
  cell_top_.resize(static_cast<size_t>(cells_) * cells_);
  for (int j = 0; j < cells_; ++j) {
    for (int i = 0; i < cells_; ++i) {
      Eigen::Vector2d g;
      const double h = Height(-half_size_ + (i + 0.5) * cell_size_, -half_size_ + (j + 0.5) * cell_size_, &g);
      cell_top_[static_cast<size_t>(j) * cells_ + i] = h + g.cwiseAbs().sum() * a + curvature_ * a * a;
    }
  }
}

double HeightField::CellExit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t, double* top) const {
  const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
  const int i = std::clamp(static_cast<int>(std::floor((x + half_size_) / cell_size_)), 0, cells_ - 1);
  const int j = std::clamp(static_cast<int>(std::floor((y + half_size_) / cell_size_)), 0, cells_ - 1);
  *top = cell_top_[static_cast<size_t>(j) * cells_ + i];
  double t_exit = detail::kInf;
  const double lo[2] = {-half_size_ + i * cell_size_, -half_size_ + j * cell_size_};
  for (int k = 0; k < 2; ++k) {
    if (d[k] > 0.0) t_exit = std::min(t_exit, (lo[k] + cell_size_ - o[k]) / d[k]);
    if (d[k] < 0.0) t_exit = std::min(t_exit, (lo[k] - o[k]) / d[k]);
  }
  return t_exit;
}

double HeightField::Height(double x, double y) const { return Height(x, y, nullptr); }

double HeightField::Height(double x, double y, Eigen::Vector2d* gradient) const {
  double h = base_;
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  const Eigen::Vector2d p(x, y);
  for (const Wave& w : waves_) {
    const double arg = w.wave_vector.dot(p) + w.phase_rad;
    h += w.amplitude_m * std::sin(arg);
    if (gradient) g += w.amplitude_m * std::cos(arg) * w.wave_vector;
  }
  for (const Bump& b : bumps_) {
    const Eigen::Vector2d r = p - b.centre;
    const double s2 = b.sigma_m * b.sigma_m;
    const double e = b.height_m * std::exp(-r.squaredNorm() / (2.0 * s2));
    h += e;
    if (gradient) g -= e / s2 * r;
  }
  if (gradient) *gradient = g;
  return h;
}

double HeightField::SignedDistance(const Eigen::Vector3d& p) const {
  // Closest point on the graph over the domain by Gauss-Newton on |p - (q, h(q))|^2, from q = p.xy.
  auto clamp_domain = [&](Eigen::Vector2d q) { return q.cwiseMax(-half_size_).cwiseMin(half_size_); };
  const Eigen::Vector2d start = clamp_domain(p.head<2>());
  Eigen::Vector2d q = start;
  for (int it = 0; it < 30; ++it) {
    Eigen::Vector2d g;
    const double h = Height(q.x(), q.y(), &g);
    const Eigen::Vector2d r_xy = q - p.head<2>();
    const double r_z = h - p.z();
    const Eigen::Vector2d jtr = r_xy + g * r_z;
    // (I + g g^T)^-1 = I - g g^T / (1 + |g|^2)
    const Eigen::Vector2d delta = -(jtr - g * (g.dot(jtr) / (1.0 + g.squaredNorm())));
    q = clamp_domain(q + delta);
    if (delta.squaredNorm() < 1e-26) break;
  }
  const double h_start = Height(start.x(), start.y());
  double dist = (p - Eigen::Vector3d(q.x(), q.y(), Height(q.x(), q.y()))).norm();
  dist = std::min(dist, (p - Eigen::Vector3d(start.x(), start.y(), h_start)).norm());
  const double graph = p.z() >= h_start ? dist : -dist;
  // The column's sides and bottom: an exact box SDF, open at the top.
  const Eigen::Vector3d box(std::abs(p.x()) - half_size_, std::abs(p.y()) - half_size_, bottom_ - p.z());
  const double box_sdf = box.cwiseMax(0.0).norm() + std::min(box.maxCoeff(), 0.0);
  return std::max(graph, box_sdf);
}

namespace {

// Root of f in [a, b] with g(a) = sign f(a) > 0 > g(b): regula falsi with the Illinois modification
// (superlinear), stopping when |f| <= tolerance or the bracket is below 1e-12 m.
template <typename Eval>
double Refine(const Eval& eval, double a, double ga, double b, double gb, double sign) {
  constexpr double kTolerance = 1e-10;
  int side = 0;
  for (int k = 0; k < 100; ++k) {
    double m = (a * gb - b * ga) / (gb - ga);
    if (!(m > a && m < b)) m = 0.5 * (a + b);
    double unused;
    const double gm = sign * eval(m, &unused);
    if (std::abs(gm) <= kTolerance || b - a < 1e-12) return m;
    if (gm > 0.0) {
      a = m;
      ga = gm;
      if (side == 1) gb *= 0.5;
      side = 1;
    } else {
      b = m;
      gb = gm;
      if (side == -1) ga *= 0.5;
      side = -1;
    }
  }
  return b;
}

}  // namespace

double HeightField::Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max) const {
  double t_enter, t_exit;
  if (!detail::RaySlab(o, d, Eigen::Vector3d(-half_size_, -half_size_, bottom_),
                       Eigen::Vector3d(half_size_, half_size_, max_height_), &t_enter, &t_exit)) {
    return -1.0;
  }
  if (t_exit <= t_min || t_enter >= t_max) return -1.0;
  const Eigen::Vector2d d_xy = d.head<2>();
  const double d_xy_norm = d_xy.norm();
  // Along the ray f(t) = z(t) - h(x(t), y(t)) has |f'| <= lip and |f''| <= curv.
  const double lip = std::abs(d.z()) + lipschitz_ * d_xy_norm;
  const double curv = curvature_ * d_xy_norm * d_xy_norm;
  auto eval = [&](double t, double* df) {
    Eigen::Vector2d g;
    const double h = Height(o.x() + t * d.x(), o.y() + t * d.y(), &g);
    *df = d.z() - g.dot(d_xy);
    return o.z() + t * d.z() - h;
  };
  double t = t_min, df;
  if (t_enter > t_min) {
    t = t_enter;
    if (eval(t, &df) <= 0.0) return t;  // enters through a side or the bottom face of the solid column
  }
  const double t_end = std::min(t_exit, t_max);
  double f = eval(t, &df);
  const double sign = f < 0.0 ? -1.0 : 1.0;  // inside: look for the way out
  constexpr double kTolerance = 1e-10;       // |f| bounds the distance to the surface [m]
  for (int it = 0; it < 100000 && t < t_end; ++it) {
    const double g = sign * f, dg = sign * df;
    if (g <= kTolerance && t > t_min && t < t_max) return t;
    // Safe step: no crossing while g + g' s - curv/2 s^2 > 0, nor while g - lip s > 0.
    double step = 0.0;
    if (g > 0.0) {
      const double denom = -dg + std::sqrt(dg * dg + 2.0 * curv * g);
      step = std::max(g / lip, denom > 0.0 ? 2.0 * g / denom : detail::kInf);
    }
    if (sign > 0.0 && g > 0.0) {  // above: skip the rest of the cell when the ray stays over its bound
      double top;
      const double t_cell = std::min(CellExit(o, d, t, &top), t_end);
      if (t_cell > t && std::min(o.z() + t * d.z(), o.z() + t_cell * d.z()) > top) step = std::max(step, t_cell - t);
    }
    step = std::max(step, 1e-5 + 1e-4 * std::abs(t));  // may cross a grazed crest: bracketed below
    const double t_next = std::min(t + step, t_end);
    double df_next;
    const double f_next = eval(t_next, &df_next);
    if (sign * f_next < 0.0) return Refine(eval, t, sign * f, t_next, sign * f_next, sign);
    t = t_next;
    f = f_next;
    df = df_next;
  }
  if (sign * f <= kTolerance && t > t_min && t < t_max) return t;
  // Still inside when leaving the column: the ray exits through a side or the bottom face.
  if (sign < 0.0 && t_exit < t_max) return t_exit;
  return -1.0;
}

Eigen::AlignedBox3d HeightField::Bounds() const {
  return Eigen::AlignedBox3d(Eigen::Vector3d(-half_size_, -half_size_, bottom_),
                             Eigen::Vector3d(half_size_, half_size_, max_height_));
}

}  // namespace voxfuse::sim
