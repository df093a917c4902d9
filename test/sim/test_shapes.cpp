// Shapes: SDF against closed-form values, and ray intersection against the SDF (hit on the surface, free
// space before it, no surface skipped on a miss).
#include <voxfuse/core/error.hpp>
#include <voxfuse/sim/shapes.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

namespace voxfuse::sim {
namespace {

using Eigen::Vector3d;

Pose RotatedAt(const Vector3d& t, const Vector3d& axis, double angle) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

constexpr double kExact = 1e-12;  // closed-form SDFs agree to rounding

TEST(ShapeSdf, OrientedBox) {
  const Pose T = RotatedAt({0.3, -0.2, 1.0}, {1, 2, 3}, 0.7);
  const Box box(T, {0.2, 0.1, 0.05});
  EXPECT_NEAR(box.SignedDistance(T * Vector3d(0, 0, 0)), -0.05, kExact);
  EXPECT_NEAR(box.SignedDistance(T * Vector3d(0.2, 0.0, 0.0)), 0.0, kExact);
  EXPECT_NEAR(box.SignedDistance(T * Vector3d(0.5, 0.0, 0.0)), 0.3, kExact);
  EXPECT_NEAR(box.SignedDistance(T * Vector3d(0.0, -0.13, 0.0)), 0.03, kExact);
  EXPECT_NEAR(box.SignedDistance(T * Vector3d(0.0, 0.08, 0.0)), -0.02, kExact);
  EXPECT_NEAR(box.SignedDistance(T * Vector3d(0.23, 0.14, -0.17)), std::sqrt(0.03 * 0.03 + 0.04 * 0.04 + 0.12 * 0.12),
              kExact);
  EXPECT_TRUE(box.Bounds().contains(T * Vector3d(0.2, -0.1, 0.05)));
}

TEST(ShapeSdf, InsideOutBoxIsTheRoomSeenFromInside) {
  const InsideOutBox room(RotatedAt({0, 0, 1.25}, {0, 0, 1}, 0.0), {2.0, 1.5, 1.25});
  EXPECT_NEAR(room.SignedDistance({0, 0, 1.25}), 1.25, kExact);
  EXPECT_NEAR(room.SignedDistance({1.9, 0, 1.25}), 0.1, kExact);
  EXPECT_NEAR(room.SignedDistance({2.5, 0, 1.25}), -0.5, kExact);
}

TEST(ShapeSdf, Sphere) {
  const Sphere s({1, 2, 3}, 0.5);
  EXPECT_NEAR(s.SignedDistance({1, 2, 3}), -0.5, kExact);
  EXPECT_NEAR(s.SignedDistance({1, 2, 3.5}), 0.0, kExact);
  EXPECT_NEAR(s.SignedDistance({1, 3, 3}), 0.5, kExact);
}

TEST(ShapeSdf, CappedCylinderAlongAnArbitraryAxis) {
  const Vector3d a(0.1, 0.2, 0.3), axis = Vector3d(1, -1, 2).normalized();
  const Vector3d perp = axis.unitOrthogonal();
  const double r = 0.05, len = 0.14;
  const Cylinder c(a, a + len * axis, r);
  const Vector3d mid = a + 0.5 * len * axis;
  EXPECT_NEAR(c.SignedDistance(mid), -r, kExact);                              // closer to the side
  EXPECT_NEAR(c.SignedDistance(mid + 0.03 * perp), -0.02, kExact);             // inside, near the side
  EXPECT_NEAR(c.SignedDistance(mid + 0.06 * axis), -0.01, kExact);             // inside, near a cap
  EXPECT_NEAR(c.SignedDistance(mid + 0.2 * perp), 0.15, kExact);               // beside
  EXPECT_NEAR(c.SignedDistance(a - 0.1 * axis + 0.02 * perp), 0.1, kExact);    // below the cap
  EXPECT_NEAR(c.SignedDistance(a - 0.03 * axis + 0.09 * perp), 0.05, kExact);  // off the rim: 3-4-5
  EXPECT_NEAR(c.SignedDistance(a + len * axis + r * perp), 0.0, kExact);       // on the rim
}

TEST(ShapeSdf, Capsule) {
  const Vector3d a(0, 0, 0), b(0.4, 0.3, 0.0);  // length 0.5
  const Capsule c(a, b, 0.1);
  EXPECT_NEAR(c.SignedDistance(0.5 * (a + b)), -0.1, kExact);
  EXPECT_NEAR(c.SignedDistance(0.5 * (a + b) + Vector3d(0, 0, 0.25)), 0.15, kExact);
  EXPECT_NEAR(c.SignedDistance(b + 0.3 * (b - a).normalized()), 0.2, kExact);  // beyond the end cap
  EXPECT_NEAR(c.SignedDistance(a + Vector3d(0, 0, -0.1)), 0.0, kExact);
}

TEST(ShapeSdf, HalfSpace) {
  const HalfSpace ground({0, 0, 2}, 0.5);  // z <= 0.5, normal normalised
  EXPECT_NEAR(ground.SignedDistance({3, -7, 1.5}), 1.0, kExact);
  EXPECT_NEAR(ground.SignedDistance({3, -7, 0.0}), -0.5, kExact);
  EXPECT_EQ(ground.Bounds().min().z(), 0.5);
  EXPECT_EQ(ground.Bounds().max().z(), 0.5);
}

HeightField TestTerrain() {
  return HeightField(10.0, 0.2, {{0.4, {0.3, 0.1}, 0.5}, {0.08, {-0.9, 0.7}, 1.0}},
                     {{0.8, {2.0, -1.0}, 2.5}, {-0.5, {-3.0, 3.0}, 3.0}});
}

TEST(ShapeSdf, HeightFieldMatchesBruteForceClosestPoint) {
  const HeightField hf = TestTerrain();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-8.0, 8.0), dz(-0.4, 0.4);
  for (int i = 0; i < 40; ++i) {
    const double x = xy(rng), y = xy(rng);
    const Vector3d p(x, y, hf.Height(x, y) + dz(rng));
    EXPECT_NEAR(hf.SignedDistance({x, y, hf.Height(x, y)}), 0.0, 1e-12);
    // Brute force: min distance over a grid of graph points, then a finer grid round the best one.
    double best = 1e9, bx = x, by = y;
    for (double step : {0.01, 0.0005}) {
      const double cx = bx, cy = by;
      for (int a = -60; a <= 60; ++a) {
        for (int b = -60; b <= 60; ++b) {
          const double qx = cx + a * step, qy = cy + b * step;
          const double d = (p - Vector3d(qx, qy, hf.Height(qx, qy))).norm();
          if (d < best) best = d, bx = qx, by = qy;
        }
      }
    }
    const double sign = p.z() >= hf.Height(x, y) ? 1.0 : -1.0;
    // Grid step 0.5 mm: the brute-force distance overestimates by at most step^2 / d ~ 1e-5 m.
    EXPECT_NEAR(hf.SignedDistance(p), sign * best, 2e-5) << p.transpose();
  }
}

// Checks a shape's Intersect against its SDF on random rays from outside and from inside.
void CheckRaysAgainstSdf(const Shape& shape, std::uint32_t seed, int rays = 400) {
  const Eigen::AlignedBox3d box = shape.Bounds();
  const Vector3d centre = box.center(), half = 0.5 * box.sizes();
  const double radius = 1.5 * half.norm();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  auto in_box = [&]() { return Vector3d(centre + half.cwiseProduct(Vector3d(uni(rng), uni(rng), uni(rng)))); };
  int hits = 0, inside = 0;
  for (int i = 0; i < rays; ++i) {
    Vector3d origin;
    if (i % 4 == 3) {  // from inside the solid: the exit point
      do origin = in_box();
      while (shape.SignedDistance(origin) >= -1e-3);
      ++inside;
    } else {
      origin = centre + radius * Vector3d(uni(rng), uni(rng), uni(rng)).normalized();
    }
    const Vector3d dir = (i % 4 == 3 ? Vector3d(uni(rng), uni(rng), uni(rng)) : in_box() - origin).normalized();
    const double sign = shape.SignedDistance(origin) > 0.0 ? 1.0 : -1.0;
    const double t = shape.Intersect(origin, dir, 0.0, 1e3);
    if (t > 0.0) {
      ++hits;
      EXPECT_LT(std::abs(shape.SignedDistance(origin + t * dir)), 1e-6) << "ray " << i;
      for (double f : {0.1, 0.5, 0.9, 0.99}) {  // the same side of the surface all the way to the hit
        const double s = f * t - 1e-7;
        if (s > 0.0) {
          EXPECT_GT(sign * shape.SignedDistance(origin + s * dir), 0.0) << "ray " << i << " f " << f;
        }
      }
    } else {
      // A miss: the origin side holds along the whole ray through the bounds (200 samples).
      ASSERT_GT(sign, 0.0) << "a ray from inside must leave the solid";
      for (int k = 1; k <= 200; ++k) EXPECT_GT(shape.SignedDistance(origin + (2.0 * radius * k / 200) * dir), 0.0);
    }
  }
  EXPECT_GT(hits, rays / 4);  // rays aim into the bounds: many must hit
  EXPECT_GT(inside, 0);
}

TEST(ShapeIntersect, AgreesWithSdf) {
  CheckRaysAgainstSdf(Box(RotatedAt({0.3, -0.2, 1.0}, {1, 2, 3}, 0.7), {0.2, 0.1, 0.05}), 1);
  CheckRaysAgainstSdf(Sphere({1, 2, 3}, 0.5), 2);
  CheckRaysAgainstSdf(Cylinder({0.1, 0.2, 0.3}, {0.2, 0.1, 0.45}, 0.05), 3);
  CheckRaysAgainstSdf(Capsule({0, 0, 0}, {0.4, 0.3, 0.0}, 0.1), 4);
  CheckRaysAgainstSdf(TestTerrain(), 5);
}

TEST(ShapeIntersect, HalfSpaceAndInsideOutBox) {
  const HalfSpace ground({0, 0, 1}, 0.0);
  EXPECT_NEAR(ground.Intersect({0, 0, 2}, Vector3d(1, 0, -1).normalized(), 0.0, 10.0), 2.0 * std::sqrt(2.0), 1e-12);
  EXPECT_LT(ground.Intersect({0, 0, 2}, Vector3d(1, 0, 1).normalized(), 0.0, 10.0), 0.0);
  EXPECT_LT(ground.Intersect({0, 0, 2}, {0, 0, -1}, 0.0, 1.5), 0.0);  // beyond t_max
  const InsideOutBox room(Pose(Eigen::Translation3d(0, 0, 1.25)), {2.0, 1.5, 1.25});
  EXPECT_NEAR(room.Intersect({0.5, 0, 1}, {1, 0, 0}, 0.0, 10.0), 1.5, 1e-12);
  EXPECT_NEAR(room.Intersect({0.5, 0, 1}, {0, 0, -1}, 0.0, 10.0), 1.0, 1e-12);
}

TEST(ShapeIntersect, AxisParallelRaysAndEdges) {
  const Box box(Pose::Identity(), {1, 1, 1});
  EXPECT_NEAR(box.Intersect({-3, 0, 0}, {1, 0, 0}, 0.0, 10.0), 2.0, 1e-12);
  EXPECT_NEAR(box.Intersect({-3, 1, 1}, {1, 0, 0}, 0.0, 10.0), 2.0, 1e-12);  // along an edge
  EXPECT_LT(box.Intersect({-3, 1.0001, 0}, {1, 0, 0}, 0.0, 10.0), 0.0);
  const Cylinder cyl({0, 0, -1}, {0, 0, 1}, 0.5);
  EXPECT_NEAR(cyl.Intersect({0.2, 0.1, -4}, {0, 0, 1}, 0.0, 10.0), 3.0, 1e-12);        // parallel to the axis
  EXPECT_NEAR(cyl.Intersect({0.5, 0, -4}, Vector3d(0, 0, 1), 0.0, 10.0), 3.0, 1e-12);  // down the rim
  EXPECT_NEAR(cyl.Intersect({-3, 0, 1}, {1, 0, 0}, 0.0, 10.0), 2.5, 1e-12);            // grazing the top cap's rim
}

TEST(ShapeIntersect, HeightFieldVerticalRayGivesTheHeight) {
  const HeightField hf = TestTerrain();
  for (double x : {-7.3, -1.0, 0.0, 2.2, 9.9}) {
    for (double y : {-9.1, 0.4, 5.5}) {
      const double t = hf.Intersect({x, y, 10.0}, {0, 0, -1}, 0.0, 100.0);
      EXPECT_NEAR(10.0 - t, hf.Height(x, y), 1e-10);
    }
  }
  EXPECT_LT(hf.Intersect({10.5, 0, 10.0}, {0, 0, -1}, 0.0, 100.0), 0.0);  // outside the domain
}

TEST(ShapeConstruction, RejectsInvalidSizes) {
  EXPECT_THROW(Box(Pose::Identity(), {0.1, 0.0, 0.1}), Error);
  EXPECT_THROW(Sphere({0, 0, 0}, -1.0), Error);
  EXPECT_THROW(Cylinder({0, 0, 0}, {0, 0, 0}, 0.1), Error);
  EXPECT_THROW(Capsule({0, 0, 0}, {1, 0, 0}, 0.0), Error);
  EXPECT_THROW(HalfSpace({0, 0, 0}, 1.0), Error);
}

}  // namespace
}  // namespace voxfuse::sim
