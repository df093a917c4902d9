// KdTree against brute force, PCA normals on analytic surfaces, and ROI cropping.
#include "voxfuse/core/error.hpp"
#include "voxfuse/core/kdtree.hpp"
#include "voxfuse/core/normals.hpp"
#include "voxfuse/recognition/roi.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace voxfuse {
namespace {

std::vector<Eigen::Vector3d> RandomPoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(u(rng), u(rng), 0.3 * u(rng));
  // Duplicates and a grid-aligned cluster exercise ties and equal split coordinates.
  for (int i = 0; i < 50; ++i) pts.push_back(pts[i * 7]);
  for (int i = 0; i < 64; ++i) pts.emplace_back(0.1 * (i % 4), 0.1 * ((i / 4) % 4), 0.1 * (i / 16));
  return pts;
}

TEST(KdTree, RadiusAndKnnMatchBruteForceExactly) {
  const auto pts = RandomPoints(5000, 1);
  const KdTree tree(pts, 8);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1.1, 1.1);
  for (int q = 0; q < 200; ++q) {
    const Eigen::Vector3d c(u(rng), u(rng), 0.3 * u(rng));
    const double r = 0.02 + 0.2 * (q % 5);
    std::vector<int> expect;
    std::vector<std::pair<double, int>> by_dist;
    for (int i = 0; i < static_cast<int>(pts.size()); ++i) {
      const double d2 = (pts[i] - c).squaredNorm();
      if (d2 <= r * r) expect.push_back(i);
      by_dist.emplace_back(d2, i);
    }
    std::vector<int> got;
    std::vector<double> sq;
    tree.RadiusSearch(c, r, got, sq);
    ASSERT_EQ(got, expect) << "query " << q;
    for (size_t i = 0; i < got.size(); ++i) EXPECT_DOUBLE_EQ(sq[i], (pts[got[i]] - c).squaredNorm());

    std::sort(by_dist.begin(), by_dist.end());
    const int k = 1 + q % 17;
    const auto knn = tree.Knn(c, k);
    ASSERT_EQ(static_cast<int>(knn.size()), k);
    for (int i = 0; i < k; ++i) EXPECT_EQ(knn[i], by_dist[i].second) << "query " << q << " rank " << i;
    double d2 = 0;
    EXPECT_EQ(tree.Nearest(c, &d2), by_dist[0].second);
    EXPECT_DOUBLE_EQ(d2, by_dist[0].first);
  }
}

TEST(KdTree, SkipsNonFinitePointsAndHandlesEmpty) {
  std::vector<Eigen::Vector3d> pts = {{0, 0, 0}, {NAN, 0, 0}, {1, 0, 0}};
  const KdTree tree(pts);
  EXPECT_EQ(tree.size(), 2u);
  EXPECT_EQ(tree.RadiusSearch({0.5, 0, 0}, 10.0), (std::vector<int>{0, 2}));
  EXPECT_EQ(tree.Knn({0.9, 0, 0}, 5), (std::vector<int>{2, 0}));
  const KdTree empty(std::vector<Eigen::Vector3d>{});
  EXPECT_EQ(empty.Nearest({0, 0, 0}), -1);
  EXPECT_TRUE(empty.RadiusSearch({0, 0, 0}, 1.0).empty());
  EXPECT_THROW(KdTree(pts, 0), Error);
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
  const auto result = EstimateNormals(cloud, NormalEstimationConfig{0.015, 0, 2}, centre);
  EXPECT_EQ(result.num_invalid, 0);
  double max_err = 0, sum_err = 0;
  for (int i = 0; i < n; ++i) {
    const double e = AngleDeg(cloud.normals[i], centre - cloud.points[i]);
    max_err = std::max(max_err, e);
    sum_err += e;
  }
  std::printf("sphere normals: mean error %.3f deg, max %.3f deg\n", sum_err / n, max_err);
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
  auto result = EstimateNormals(cloud, NormalEstimationConfig{0.03, 0, 1});
  EXPECT_EQ(result.num_invalid, 0);
  for (size_t i = 0; i < cloud.size(); ++i) {
    ASSERT_LT(AngleDeg(cloud.normals[i], normal), 1e-6);  // exact plane: only rounding error
    ASSERT_NEAR(result.curvature[i], 0.0, 1e-9);
  }
  // Viewpoint below the plane flips all of them; max_neighbors and threads do not change the answer.
  PointCloud below = cloud;
  EstimateNormals(below, NormalEstimationConfig{0.03, 12, 2}, Eigen::Vector3d(0, 0, -3));
  for (size_t i = 0; i < cloud.size(); ++i) ASSERT_LT(AngleDeg(below.normals[i], -normal), 1e-6);
}

TEST(Normals, IsolatedPointsGetNaNAndAreCounted) {
  PointCloud cloud;
  cloud.points = {{0, 0, 0}, {0.001, 0, 0}, {5, 5, 5}};
  const auto result = EstimateNormals(cloud, NormalEstimationConfig{0.01, 0, 1});
  EXPECT_EQ(result.num_invalid, 3);
  EXPECT_FALSE(cloud.normals[2].allFinite());
  EXPECT_THROW(EstimateNormals(cloud, NormalEstimationConfig{-1.0, 0, 1}), Error);
}

TEST(Roi, BoxesKeepExactlyTheInsidePointsWithAttributes) {
  PointCloud cloud;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      cloud.points.emplace_back(i * 0.1, j * 0.1, 0.0);
      cloud.normals.emplace_back(0, 0, 1);
      cloud.colors.emplace_back(i / 10.f, j / 10.f, 0.f);
    }
  cloud.points.emplace_back(NAN, 0, 0);
  cloud.normals.emplace_back(0, 0, 1);
  cloud.colors.emplace_back(0, 0, 0);

  const auto aabb = recognition::CropToBox(cloud, recognition::AxisAlignedBox{{0.15, 0.25, -1}, {0.45, 0.55, 1}});
  EXPECT_EQ(aabb.indices.size(), 3u * 3u);  // x in {0.2, 0.3, 0.4}, y in {0.3, 0.4, 0.5}
  ASSERT_EQ(aabb.cloud.normals.size(), aabb.indices.size());
  ASSERT_EQ(aabb.cloud.colors.size(), aabb.indices.size());
  for (size_t k = 0; k < aabb.indices.size(); ++k) {
    EXPECT_EQ(aabb.cloud.points[k], cloud.points[aabb.indices[k]]);
    EXPECT_EQ(aabb.cloud.colors[k], cloud.colors[aabb.indices[k]]);
  }

  // Oriented box rotated 45 degrees about z at (0.5, 0.5): a diamond with half-diagonal 0.15 * sqrt(2) ~ 0.21.
  recognition::OrientedBox obox;
  obox.T_cloud_box = Pose(Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()));
  obox.T_cloud_box.translation() = Eigen::Vector3d(0.5, 0.5, 0);
  obox.half_extents_m = Eigen::Vector3d(0.15, 0.15, 0.1);
  const auto ob = recognition::CropToBox(cloud, obox);
  for (size_t i = 0; i + 1 < cloud.size(); ++i) {
    const Eigen::Vector3d d = cloud.points[i] - Eigen::Vector3d(0.5, 0.5, 0);
    const bool inside = std::abs(d.x() + d.y()) / std::sqrt(2.0) <= 0.15 + 1e-12 &&
                        std::abs(d.x() - d.y()) / std::sqrt(2.0) <= 0.15 + 1e-12;
    const bool kept = std::count(ob.indices.begin(), ob.indices.end(), static_cast<int>(i)) > 0;
    // Points exactly on the boundary may go either way by rounding; strictly inside/outside must agree.
    if (std::abs(std::abs(d.x()) + std::abs(d.y()) - 0.15 * std::sqrt(2.0)) > 1e-9) {
      EXPECT_EQ(kept, inside) << i;
    }
  }

  // Centroid (0.45, 0.45, 0) + offsets: x, y in [0.3, 0.6].
  const auto rel = recognition::CropToRoi(cloud, recognition::CentroidRelativeBox{{-0.151, -0.151, -1}, {0.151, 0.151, 1}});
  EXPECT_EQ(rel.indices.size(), 4u * 4u);
  EXPECT_THROW(recognition::CropToBox(cloud, recognition::AxisAlignedBox{{1, 0, 0}, {0, 1, 1}}), Error);
}

}  // namespace
}  // namespace voxfuse
