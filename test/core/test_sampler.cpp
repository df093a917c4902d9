#include "analytic_volume.hpp"

#include <gtest/gtest.h>

#include <random>

namespace voxfuse {
namespace {

// Trilinear interpolation of a smooth SDF sampled at voxel centres errs by at most 3 h^2 max|f''| / 8,
// and |f''| <= 1 / R for a sphere near its surface: 1.5e-4 m here. Gradients err by O(h / R).
TEST(SdfSampler, SphereValueAndGradientMatchAnalytic) {
  const double voxel = 0.01, radius = 0.25;
  Volume volume(VolumeConfig{voxel, 0.04, "m"});
  const Eigen::Vector3d centre(0.013, -0.021, 0.007);
  auto sdf = [&](const Eigen::Vector3d& p) { return test::SphereSdf(p, centre, radius); };
  test::FillAnalytic(volume, sdf, Eigen::AlignedBox3d(centre.array() - 0.35, centre.array() + 0.35), 0.04);

  SdfSampler sampler(volume);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), band(-0.025, 0.025);
  double max_value_error = 0, max_angle_error = 0;
  int samples = 0;
  for (int i = 0; i < 2000; ++i) {
    Eigen::Vector3d dir(unit(rng), unit(rng), unit(rng));
    if (dir.norm() < 0.1) continue;
    dir.normalize();
    const Eigen::Vector3d p = centre + (radius + band(rng)) * dir;
    const auto s = sampler.Sample(p);
    ASSERT_TRUE(s.has_value()) << "inside the filled band every sample must be valid";
    max_value_error = std::max(max_value_error, std::abs(s->sdf_m - sdf(p)));
    const Eigen::Vector3d g = s->gradient.cast<double>();
    max_angle_error = std::max(max_angle_error, std::acos(std::clamp(g.normalized().dot(dir), -1.0, 1.0)));
    EXPECT_NEAR(g.norm(), 1.0, 0.05);
    ++samples;
  }
  EXPECT_GT(samples, 1500);
  EXPECT_LT(max_value_error, 0.02 * voxel);        // 3 h^2 / (8 R) = 1.5e-4 m, plus float rounding
  EXPECT_LT(max_angle_error * 180.0 / M_PI, 3.0);  // O(h/R) = 2.3 degrees
}

TEST(SdfSampler, BoxFacesAreExactAndEdgesBounded) {
  const double voxel = 0.02;
  Volume volume(VolumeConfig{voxel, 0.08, "m"});
  const Eigen::Vector3d c(0.1, 0.2, -0.1), h(0.3, 0.2, 0.25);
  auto sdf = [&](const Eigen::Vector3d& p) { return test::BoxSdf(p, c, h); };
  test::FillAnalytic(
      volume, sdf, Eigen::AlignedBox3d(c - h - Eigen::Vector3d::Constant(0.2), c + h + Eigen::Vector3d::Constant(0.2)),
      0.08);
  SdfSampler sampler(volume);
  // Mid-face the SDF is linear, which trilinear interpolation reproduces exactly (up to float rounding).
  for (double offset : {-0.05, -0.013, 0.0, 0.021, 0.05}) {
    const Eigen::Vector3d p = c + Eigen::Vector3d(h.x() + offset, 0.031, -0.017);
    const auto s = sampler.Sample(p);
    ASSERT_TRUE(s);
    EXPECT_NEAR(s->sdf_m, offset, 1e-5);
    EXPECT_NEAR(s->gradient.x(), 1.0, 1e-3);
    EXPECT_NEAR(s->gradient.y(), 0.0, 1e-3);
  }
  // Near edges and corners the SDF has a kink; interpolation error stays under half a voxel.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p =
        c + Eigen::Vector3d(u(rng) * (h.x() + 0.05), u(rng) * (h.y() + 0.05), u(rng) * (h.z() + 0.05));
    if (std::abs(sdf(p)) > 0.05) continue;
    const auto s = sampler.Sample(p);
    ASSERT_TRUE(s);
    EXPECT_LT(std::abs(s->sdf_m - sdf(p)), 0.5 * voxel);
  }
}

TEST(SdfSampler, UnobservedOrWeakVoxelsGiveNoSample) {
  Volume volume(VolumeConfig{0.02, 0.06, "m"});
  SdfSampler empty_sampler(volume);
  EXPECT_FALSE(empty_sampler.Sample(Eigen::Vector3d(0, 0, 0)));
  test::FillAnalytic(
      volume, [](const Eigen::Vector3d& p) { return p.z(); },
      Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.2, -0.2), Eigen::Vector3d(0.2, 0.2, 0.2)), 0.06);
  SdfSampler sampler(volume);
  EXPECT_TRUE(sampler.Sample(Eigen::Vector3d(0.0, 0.0, 0.01)));
  EXPECT_FALSE(sampler.Sample(Eigen::Vector3d(0.0, 0.0, 0.01), 2.0f));  // weights are 1
  EXPECT_FALSE(sampler.Sample(Eigen::Vector3d(0.0, 0.0, 0.2)));         // outside the band
  EXPECT_FALSE(sampler.Sample(Eigen::Vector3d(0.5, 0.0, 0.0)));         // outside the filled box
}

}  // namespace
}  // namespace voxfuse
