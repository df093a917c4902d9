#include "analytic_volume.hpp"

#include <voxfuse/core/raycast.hpp>

#include <gtest/gtest.h>

#include <algorithm>

namespace voxfuse {
namespace {

// Exact distance along the unit ray to the sphere, or -1.
double RaySphere(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& c, double r) {
  const Eigen::Vector3d oc = o - c;
  const double b = oc.dot(d), disc = b * b - (oc.squaredNorm() - r * r);
  if (disc < 0) return -1;
  return -b - std::sqrt(disc);
}

// Renders a sphere (radius 30 voxels, truncation 4) at `centre` seen from `eye` and checks every pixel against the
// exact intersection; the image goes to `out`.
void CheckSphere(double voxel, const Eigen::Vector3d& centre, const Eigen::Vector3d& eye, double max_depth,
                 RaycastImage* out = nullptr) {
  const double radius = 30 * voxel, trunc = 4 * voxel;
  Volume volume(VolumeConfig{voxel, trunc, "m"});
  test::FillAnalytic(
      volume, [&](const Eigen::Vector3d& p) { return test::SphereSdf(p, centre, radius); },
      Eigen::AlignedBox3d(centre.array() - 40 * voxel, centre.array() + 40 * voxel), trunc);
  const double f = 26.0 * (centre - eye).norm() / radius;  // the sphere spans 52 pixels
  PinholeCamera camera{160, 120, f, f, 79.5, 59.5};
  const Pose T_world_camera = LookAt(eye, centre, Eigen::Vector3d(0, -1, 0));
  const RaycastImage image = Raycast(volume, camera, T_world_camera, RaycastConfig{0.1, max_depth, 0.0f, 0.8, 0});

  std::vector<double> errors;
  int false_hits = 0, misses = 0;
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      const Eigen::Vector3d ray_c = camera.RayDirection(u, v);
      const Eigen::Vector3d dir = (T_world_camera.linear() * ray_c).normalized();
      const double t = RaySphere(T_world_camera.translation(), dir, centre, radius);
      const float z = image.depth(u, v);
      // Grazing rays near the silhouette may legitimately miss the thin band: only judge clear cases.
      const bool clear_hit = t > 0 && RaySphere(T_world_camera.translation(), dir, centre, radius - 2 * voxel) > 0;
      if (clear_hit && z <= 0) ++misses;
      if (t < 0 && z > 0) ++false_hits;
      if (clear_hit && z > 0) errors.push_back(std::abs(z - t * dir.dot(T_world_camera.linear().col(2))));
    }
  ASSERT_GT(errors.size(), 1000u);
  EXPECT_EQ(misses, 0);
  EXPECT_EQ(false_hits, 0);
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.05 * voxel);  // interpolation error on a smooth sphere is ~1e-4 m
  EXPECT_LT(*std::max_element(errors.begin(), errors.end()), 0.5 * voxel);
  if (out) *out = image;
}

TEST(Raycast, SphereDepthMatchesExactIntersection) {
  RaycastImage image;
  CheckSphere(0.01, Eigen::Vector3d(0.2, -0.1, 1.5), Eigen::Vector3d(0.2, -0.1, 0.0), 5.0, &image);
  const PinholeCamera camera{160, 120, 130.0, 130.0, 79.5, 59.5};
  // The centre pixel's normal faces the camera.
  const Eigen::Vector3f n = image.normals_camera[60 * camera.width + 80];
  EXPECT_LT(n.z(), -0.95f);
  const RgbImage shaded = ShadeNormals(image);
  EXPECT_GT(shaded.At(80, 60)[0], 150);  // lit where facing the headlight
  EXPECT_EQ(shaded.At(0, 0)[0], 0);      // background
}

TEST(Raycast, FindsSurfacesBeyondEmptyNodesOfTheTree) {
  // 5 cm voxels, the sphere 300 m away: rays cross missing leaves (8 voxels), lower nodes (128) and an upper-node
  // boundary (4096 voxels = 205 m), on both sides of the origin, all skipped whole; none may skip the sphere.
  CheckSphere(0.05, Eigen::Vector3d(-120.0, 40.0, 180.0), Eigen::Vector3d(60.0, -20.0, -60.0), 400.0);
}

TEST(LookAt, BuildsAnOpticalFrame) {
  const Pose T = LookAt(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1));
  EXPECT_LT((T.linear().col(2) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);   // z forward
  EXPECT_LT((T.linear().col(0) - Eigen::Vector3d(1, 0, 0)).norm(), 1e-12);   // x right
  EXPECT_LT((T.linear().col(1) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);  // y down
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
}

}  // namespace
}  // namespace voxfuse
