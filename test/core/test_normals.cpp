// PCA normals: the shared PcaOfNeighbours routine and EstimateNormals on analytic surfaces.
#include "voxfuse/core/error.hpp"
#include "voxfuse/core/normals.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

namespace voxfuse {
namespace {

NormalEstimationConfig Config(double radius_m, int max_neighbors, int num_threads) {
  NormalEstimationConfig c;
  c.radius_m = radius_m;
  c.max_neighbors = max_neighbors;
  c.num_threads = num_threads;
  return c;
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

TEST(Normals, SphereNormalsAreRadialAndFaceTheViewpoint) {
  // Fibonacci sphere of radius 0.1 m, ~4 mm spacing; the viewpoint at the centre makes normals point inward.
  PointCloud cloud;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, r = std::sqrt(1 - z * z), phi = i * M_PI * (3 - std::sqrt(5.0));
    cloud.points.emplace_back(0.1 * r * std::cos(phi) + 1.0, 0.1 * r * std::sin(phi), 0.1 * z);
  }
  const Eigen::Vector3d centre(1.0, 0, 0);
  const auto result = EstimateNormals(cloud, Config(0.015, 0, 2), centre);
  EXPECT_EQ(result.num_invalid, 0);
  double max_err = 0, sum_err = 0;
  for (int i = 0; i < n; ++i) {
    const double e = AngleDeg(cloud.normals[i], centre - cloud.points[i]);
    max_err = std::max(max_err, e);
    sum_err += e;
  }
  RecordProperty("mean_error_deg", std::to_string(sum_err / n));
  RecordProperty("max_error_deg", std::to_string(max_err));
  // PCA on a spherical cap gives the radial direction at the cap's centroid, not at p: the irregular Fibonacci
  // sampling (~36 points per 15 mm cap) moves the centroid by up to ~3 mm, i.e. 3 mm / 100 mm ~ 1.7 degrees.
  EXPECT_LT(sum_err / n, 1.0);
  EXPECT_LT(max_err, 3.0);
}

TEST(Normals, PlaneNormalsAreExactAndOrientedToSensorPose) {
  PointCloud cloud;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  const Eigen::Vector3d normal = Eigen::Vector3d(0.2, -0.3, 1.0).normalized();
  const Eigen::Vector3d t1 = normal.unitOrthogonal(), t2 = normal.cross(t1);
  for (int i = 0; i < 3000; ++i) cloud.points.push_back(Eigen::Vector3d(0, 0, 1) + u(rng) * t1 + u(rng) * t2);
  Pose T_cloud_sensor = Pose::Identity();
  T_cloud_sensor.translation() = Eigen::Vector3d(0, 0, 3);  // above the plane, on the +normal side
  cloud.T_cloud_sensor = T_cloud_sensor;
  auto result = EstimateNormals(cloud, Config(0.03, 0, 1));
  EXPECT_EQ(result.num_invalid, 0);
  for (size_t i = 0; i < cloud.size(); ++i) {
    ASSERT_LT(AngleDeg(cloud.normals[i], normal), 1e-6);  // exact plane: only rounding error
    ASSERT_NEAR(result.curvature[i], 0.0, 1e-9);
  }
  // Viewpoint below the plane flips all of them; max_neighbors and threads do not change the answer.
  PointCloud below = cloud;
  EstimateNormals(below, Config(0.03, 12, 2), Eigen::Vector3d(0, 0, -3));
  for (size_t i = 0; i < cloud.size(); ++i) ASSERT_LT(AngleDeg(below.normals[i], -normal), 1e-6);
}

TEST(Normals, IsolatedPointsGetNaNAndAreCounted) {
  PointCloud cloud;
  cloud.points = {{0, 0, 0}, {0.001, 0, 0}, {5, 5, 5}};
  const auto result = EstimateNormals(cloud, Config(0.01, 0, 1));
  EXPECT_EQ(result.num_invalid, 3);
  EXPECT_FALSE(cloud.normals[2].allFinite());
  EXPECT_THROW(EstimateNormals(cloud, Config(-1.0, 0, 1)), Error);
}

TEST(PcaOfNeighbours, RecoversAPlaneAndItsCovariance) {
  // Points on a tilted plane: the normal is exact up to rounding, the covariance is the sample covariance and
  // its smallest eigenvalue is zero.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.3, 1.0).normalized();
  const Eigen::Vector3d a = n.unitOrthogonal(), b = n.cross(a);
  std::vector<Eigen::Vector3d> pts;
  std::vector<int> all;
  for (int i = 0; i < 2000; ++i) {
    pts.push_back(Eigen::Vector3d(3, -2, 1) + u(rng) * a + u(rng) * b);
    all.push_back(i);
  }
  const LocalPca pca = PcaOfNeighbours(pts, all, pts[0]);
  ASSERT_TRUE(pca.valid());
  EXPECT_GT(std::abs(pca.normal.dot(n)), 1.0 - 1e-12);
  EXPECT_NEAR(pca.normal.norm(), 1.0, 1e-12);
  EXPECT_TRUE(pca.axes.col(0).isApprox(pca.normal));
  EXPECT_NEAR(pca.eigenvalues[0], 0.0, 1e-12);
  EXPECT_LE(pca.eigenvalues[0], pca.eigenvalues[1]);
  EXPECT_LE(pca.eigenvalues[1], pca.eigenvalues[2]);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  cov /= static_cast<double>(pts.size());
  EXPECT_LT((pca.covariance - cov).norm(), 1e-12);
}

TEST(PcaOfNeighbours, FailureIsNaNEverywhere) {
  const std::vector<Eigen::Vector3d> pts = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {NAN, 0, 0}};
  for (const std::vector<int>& idx : {std::vector<int>{}, std::vector<int>{0, 1}, std::vector<int>{0, 1, 3}}) {
    const LocalPca pca = PcaOfNeighbours(pts, idx, pts[0]);
    EXPECT_FALSE(pca.valid());
    EXPECT_TRUE(pca.normal.array().isNaN().all());
    EXPECT_TRUE(pca.covariance.array().isNaN().all());
    EXPECT_TRUE(pca.eigenvalues.array().isNaN().all());
    EXPECT_TRUE(pca.axes.array().isNaN().all());
  }
  EXPECT_TRUE(PcaOfNeighbours(pts, {0, 1, 2}, pts[0]).valid());  // three points: a plane
}

}  // namespace
}  // namespace voxfuse
