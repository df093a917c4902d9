// Solid primitives with exact signed distance and exact ray intersection, for building scenes.
#pragma once

#include <voxfuse/sim/scene.hpp>

#include <vector>

namespace voxfuse::sim {

// Conventions for every shape below:
//  - SignedDistance() is positive outside the solid, negative inside, zero on the surface, and exact
//    (the Euclidean distance to the surface), except where a class says otherwise.
//  - Intersect() returns the smallest t in (t_min, t_max) where the ray crosses the surface, from outside or
//    from inside (the exit point), or -1 when there is none. `dir` must be unit length.
//  - Bounds() is an axis-aligned box containing the whole surface (it may be infinite, e.g. a half-space).
// Constructors throw voxfuse::Error on invalid sizes.

/// Oriented box: half extents along the axes of T_world_box, centred on its origin.
class Box final : public Shape {
 public:
  Box(const Pose& T_world_box, const Eigen::Vector3d& half_extents_m);
  double SignedDistance(const Eigen::Vector3d& p_world) const override;
  double Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                   double t_max) const override;
  Eigen::AlignedBox3d Bounds() const override;

 private:
  Pose T_box_world_;
  Eigen::Vector3d half_;
  Eigen::AlignedBox3d bounds_;
};

/// The solid outside an oriented box (a closed room seen from inside): SDF = -SDF(box).
class InsideOutBox final : public Shape {
 public:
  InsideOutBox(const Pose& T_world_box, const Eigen::Vector3d& half_extents_m) : box_(T_world_box, half_extents_m) {}
  double SignedDistance(const Eigen::Vector3d& p_world) const override { return -box_.SignedDistance(p_world); }
  double Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                   double t_max) const override {
    return box_.Intersect(origin, dir, t_min, t_max);
  }
  Eigen::AlignedBox3d Bounds() const override { return box_.Bounds(); }  ///< the surface (the inner walls)

 private:
  Box box_;
};

class Sphere final : public Shape {
 public:
  Sphere(const Eigen::Vector3d& centre_world, double radius_m);
  double SignedDistance(const Eigen::Vector3d& p_world) const override;
  double Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                   double t_max) const override;
  Eigen::AlignedBox3d Bounds() const override;

 private:
  Eigen::Vector3d centre_;
  double radius_;
};

/// Capped (solid, flat-ended) cylinder between two end-cap centres.
class Cylinder final : public Shape {
 public:
  Cylinder(const Eigen::Vector3d& end_a_world, const Eigen::Vector3d& end_b_world, double radius_m);
  double SignedDistance(const Eigen::Vector3d& p_world) const override;
  double Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                   double t_max) const override;
  Eigen::AlignedBox3d Bounds() const override;

 private:
  Eigen::Vector3d centre_;
  Eigen::Vector3d axis_;  ///< unit, from a to b
  double half_length_;
  double radius_;
};

/// Capsule (a pipe segment with hemispherical ends): all points within radius of the segment a-b.
class Capsule final : public Shape {
 public:
  Capsule(const Eigen::Vector3d& a_world, const Eigen::Vector3d& b_world, double radius_m);
  double SignedDistance(const Eigen::Vector3d& p_world) const override;
  double Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                   double t_max) const override;
  Eigen::AlignedBox3d Bounds() const override;

 private:
  Eigen::Vector3d a_;
  Eigen::Vector3d axis_;  ///< unit, from a to b
  double length_;
  double radius_;
};

/// Half-space {p : normal . p <= offset} (e.g. a ground plane with normal +z); the bounds are infinite.
class HalfSpace final : public Shape {
 public:
  HalfSpace(const Eigen::Vector3d& normal, double offset_m);
  double SignedDistance(const Eigen::Vector3d& p_world) const override;
  double Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                   double t_max) const override;
  Eigen::AlignedBox3d Bounds() const override;

 private:
  Eigen::Vector3d normal_;
  double offset_;
};

/// Smooth terrain z = Height(x, y) = base + sum_k A_k sin(w_k . (x, y) + phase_k)
///                                        + sum_j H_j exp(-|(x, y) - c_j|^2 / (2 sigma_j^2)),
/// as the solid {|x|, |y| <= half_size, bottom <= z <= Height(x, y)}.
/// SignedDistance: exact near the top surface (Gauss-Newton closest point on the graph, valid while the
/// distance is below the radius of curvature, metres to tens of metres here); near the sides and bottom it is
/// max(graph, box), a lower bound of the true distance outside. Intersect: steps that provably cannot cross
/// the surface (Lipschitz and curvature bounds, and per-cell height bounds on a 0.5 m grid), then bisection;
/// hits have |z - h| <= 1e-10 m. A ray grazing a crest by less than ~1e-4 * t may miss it.
class HeightField final : public Shape {
 public:
  struct Wave {
    double amplitude_m;
    Eigen::Vector2d wave_vector;  ///< [rad/m]
    double phase_rad;
  };
  struct Bump {
    double height_m;  ///< negative for a dip
    Eigen::Vector2d centre;
    double sigma_m;
  };
  HeightField(double half_size_m, double base_m, std::vector<Wave> waves, std::vector<Bump> bumps);

  double Height(double x, double y) const;
  /// Height and its gradient (dh/dx, dh/dy).
  double Height(double x, double y, Eigen::Vector2d* gradient) const;
  double MinHeight() const { return min_height_; }  ///< bound below every Height()
  double MaxHeight() const { return max_height_; }  ///< bound above every Height()
  double HalfSize() const { return half_size_; }

  double SignedDistance(const Eigen::Vector3d& p_world) const override;
  double Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                   double t_max) const override;
  Eigen::AlignedBox3d Bounds() const override;

 private:
  static constexpr double kCellSize = 0.5;  ///< target size of the cells with a height bound [m]
  /// Where the ray at t leaves its cell; *top = the cell's height bound.
  double CellExit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t, double* top) const;

  double half_size_, base_;
  std::vector<Wave> waves_;
  std::vector<Bump> bumps_;
  double min_height_, max_height_, bottom_;
  double lipschitz_;  ///< bound on |grad h|
  double curvature_;  ///< bound on the spectral norm of the Hessian of h [1/m]
  int cells_ = 1;     ///< cells per side of the bound grid
  double cell_size_ = 0.0;
  std::vector<double> cell_top_;  ///< upper bound of h over each cell, row-major in y
};

}  // namespace voxfuse::sim
