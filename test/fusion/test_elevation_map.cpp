// ElevationMap and IntegrateCloud against closed-form statistics, analytic planes and exact georeferencing.
#include <voxfuse/fusion/elevation_features.hpp>
#include <voxfuse/fusion/elevation_grids.hpp>
#include <voxfuse/fusion/elevation_integration.hpp>
#include <voxfuse/core/error.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

namespace voxfuse {
namespace {

PointCloud RandomCloud(size_t n, double extent_m, std::uint32_t seed, double noise_m) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-extent_m, extent_m);
  std::normal_distribution<double> gauss(0.0, noise_m);
  PointCloud cloud;
  for (size_t q = 0; q < n; ++q) {
    const double x = uni(rng), y = uni(rng);
    cloud.points.emplace_back(x, y, 0.2 * x - 0.1 * y + std::sin(x) + gauss(rng));
  }
  return cloud;
}

TEST(ElevationMap, WelfordMatchesDirectStatisticsPerCell) {
  const PointCloud cloud = RandomCloud(20000, 3.0, 1, 0.05);
  ElevationMapConfig mc;
  mc.cell_size_m = 0.5;
  mc.origin_world = Eigen::Vector3d::Zero();
  ElevationMap map(mc);
  CloudIntegrationConfig ic;
  ic.gate_mahalanobis = 0.0;  // plain Welford: compare with the two-pass mean and variance
  const auto stats = IntegrateCloud(map, cloud, Pose::Identity(), 7.0, ic);
  EXPECT_EQ(stats.points_fused, cloud.size());
  std::map<std::pair<int, int>, std::vector<double>> buckets;
  for (const auto& p : cloud.points)
    buckets[{static_cast<int>(std::floor(p.x() / 0.5)), static_cast<int>(std::floor(p.y() / 0.5))}].push_back(p.z());
  ASSERT_EQ(map.size(), buckets.size());
  for (const auto& [key, zs] : buckets) {
    const ElevationCell* cell = map.Find({key.first, key.second});
    ASSERT_NE(cell, nullptr);
    double mean = 0, var = 0;
    for (double z : zs) mean += z / zs.size();
    for (double z : zs) var += (z - mean) * (z - mean) / zs.size();
    EXPECT_EQ(cell->count, zs.size());
    EXPECT_NEAR(cell->mean_m, mean, 1e-5);  // float storage of values ~1 m
    EXPECT_NEAR(cell->variance_m2, var, 1e-5);
    EXPECT_FLOAT_EQ(cell->min_m, static_cast<float>(*std::min_element(zs.begin(), zs.end())));
    EXPECT_FLOAT_EQ(cell->max_m, static_cast<float>(*std::max_element(zs.begin(), zs.end())));
    EXPECT_EQ(cell->time_s, 7.0);
  }
}

TEST(ElevationMap, KalmanWithRangeNoiseIsTheInverseVarianceMean) {
  // Points of one cell at known ranges: the 1D Kalman posterior equals the inverse-variance weighted mean.
  ElevationMapConfig mc;
  mc.cell_size_m = 1.0;
  mc.origin_world = Eigen::Vector3d::Zero();
  ElevationMap map(mc);
  CloudIntegrationConfig ic;
  ic.noise_a_m = 0.02;
  ic.noise_b = 0.01;
  ic.gate_mahalanobis = 0.0;
  ic.sensor_origin_world = Eigen::Vector3d(0.5, 0.5, 0.0);
  PointCloud cloud;
  double wsum = 0, wz = 0;
  for (int k = 1; k <= 6; ++k) {
    const double z = 0.1 * k * (k % 2 ? 1 : -1);
    cloud.points.emplace_back(0.5, 0.5, z);
    const double sigma = 0.02 + 0.01 * std::abs(z);  // range = |z| from the sensor origin
    wsum += 1.0 / (sigma * sigma);
    wz += z / (sigma * sigma);
  }
  IntegrateCloud(map, cloud, Pose::Identity(), 0.0, ic);
  const ElevationCell* cell = map.Find({0, 0});
  ASSERT_NE(cell, nullptr);
  EXPECT_NEAR(cell->mean_m, wz / wsum, 1e-6);
  EXPECT_NEAR(cell->variance_m2, 1.0 / wsum, 1e-8);
}

TEST(ElevationMap, OutlierMovesMinMaxButNotTheMean) {
  ElevationMapConfig mc;
  mc.cell_size_m = 1.0;
  ElevationMap map(mc);
  PointCloud cloud;
  for (int k = 0; k < 10; ++k) cloud.points.emplace_back(0.5, 0.5, 0.01 * (k % 3));
  cloud.points.emplace_back(0.5, 0.5, 3.0);  // 3 m above a cell with 1 cm spread: far beyond the 4-sigma gate
  const auto stats = IntegrateCloud(map, cloud, Pose::Identity(), 0.0);
  EXPECT_EQ(stats.points_gated, 1u);
  const ElevationCell* cell = map.Find({0, 0});
  ASSERT_NE(cell, nullptr);
  EXPECT_LT(cell->mean_m - map.origin_world().z(), 0.02);
  EXPECT_NEAR(cell->max_m, 3.0 - map.origin_world().z(), 1e-6);
  EXPECT_EQ(cell->count, 10u);
  EXPECT_EQ(cell->gated, 1u);
}

TEST(ElevationMap, IdenticalForAnyThreadCount) {
  const PointCloud cloud = RandomCloud(100000, 10.0, 2, 0.03);
  Pose T = Pose::Identity();
  T.rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  T.translation() = Eigen::Vector3d(3, -2, 1);
  std::vector<ElevationMap> maps;
  for (int threads : {1, 2, 3}) {
    ElevationMapConfig mc;
    mc.cell_size_m = 0.1;
    ElevationMap map(mc);
    CloudIntegrationConfig ic;
    ic.num_threads = threads;
    ic.noise_a_m = 0.01;  // Kalman path with range-dependent noise
    ic.noise_b = 0.002;
    IntegrateCloud(map, cloud, T, 1.0, ic);
    IntegrateCloud(map, cloud, T * Pose(Eigen::Translation3d(0.05, 0.0, 0.01)), 2.0, ic);
    maps.push_back(std::move(map));
  }
  for (size_t m = 1; m < maps.size(); ++m) {
    ASSERT_EQ(maps[m].size(), maps[0].size());
    for (size_t q = 0; q < maps[0].size(); ++q) {
      const ElevationCell* other = maps[m].Find(maps[0].keys()[q]);
      ASSERT_NE(other, nullptr);
      EXPECT_EQ(std::memcmp(other, &maps[0].cells()[q], sizeof(ElevationCell)), 0);  // bit-identical
    }
  }
}

TEST(ElevationMap, GeoreferencedCoordinatesKeepMillimetres) {
  // A UTM-like location: x ~ 2.4e6 m, y ~ 6e5 m, z ~ 1.4e3 m. One point per 1 m cell at its centre, with a
  // millimetre pattern in z; everything must come back within 0.1 mm (float heights relative to the origin).
  const Eigen::Vector3d base(2445180.0, 604300.0, 1352.0);
  PointCloud cloud;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) cloud.points.push_back(base + Eigen::Vector3d(i + 0.5, j + 0.5, 0.001 * (i * 20 + j)));
  ElevationMapConfig mc;
  mc.cell_size_m = 1.0;
  ElevationMap map(mc);
  IntegrateCloud(map, cloud, Pose::Identity(), 0.0);
  EXPECT_EQ(map.size(), 400u);
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) {
      const Eigen::Vector3d p = cloud.points[i * 20 + j];
      const auto z = map.SampleWorld(p.x(), p.y());
      ASSERT_TRUE(z.has_value());
      EXPECT_NEAR(*z, p.z(), 1e-4);
      const auto key = map.CellOfLocal(p.x() - map.origin_world().x(), p.y() - map.origin_world().y());
      ASSERT_TRUE(key.has_value());
      const Eigen::Vector2d c = map.CellCenterWorld(*key);
      EXPECT_NEAR(c.x(), p.x(), 1e-6);
      EXPECT_NEAR(c.y(), p.y(), 1e-6);
    }
}

TEST(ElevationFeatures, PlaneSlopeStepAndRoughness) {
  // z = 0.25 x on 0.1 m cells: slope atan(0.25), roughness 0, step 0.025 m (one cell along x, diagonal too).
  ElevationMapConfig mc;
  mc.cell_size_m = 0.1;
  mc.origin_world = Eigen::Vector3d::Zero();
  ElevationMap map(mc);
  PointCloud cloud;
  for (int i = -20; i < 20; ++i)
    for (int j = -20; j < 20; ++j) cloud.points.emplace_back((i + 0.5) * 0.1, (j + 0.5) * 0.1, 0.25 * (i + 0.5) * 0.1);
  cloud.points.emplace_back(0.55, 0.55, 0.25 * 0.55 + 2.0);  // second point of cell (5, 5): its mean rises 1 m
  IntegrateCloud(map, cloud, Pose::Identity(), 0.0);
  const TerrainFeatures f = TerrainFeaturesAt(map, {-10, 3});
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(f.slope_rad, std::atan(0.25), 1e-4);
  EXPECT_NEAR(f.roughness_m, 0.0, 1e-4);
  EXPECT_NEAR(f.step_m, 0.025, 1e-5);
  EXPECT_GT(f.traversability, 0.5f);
  // Cell (5, 5) stands 1 m above the plane (mean of two points, the gate needs 3): a step for its neighbour.
  const TerrainFeatures g = TerrainFeaturesAt(map, {5, 6});
  ASSERT_TRUE(g.valid);
  EXPECT_NEAR(g.step_m, 1.0, 1e-4);   // same i, so the plane adds nothing to the difference
  EXPECT_EQ(g.traversability, 0.0f);  // step above the 0.3 m critical value
  EXPECT_GT(g.roughness_m, 0.05f);    // one cell in ~29 off the plane by 1 m: RMS residual ~0.18 m
  const auto all = ComputeTerrainFeatures(map);
  ASSERT_EQ(all.size(), map.size());
  const auto q = static_cast<size_t>(map.IndexOf({-10, 3}));
  EXPECT_EQ(all[q].slope_rad, f.slope_rad);
}

TEST(ElevationGrids, RoundTripIsLossless) {
  const PointCloud cloud = RandomCloud(30000, 4.0, 3, 0.02);
  ElevationMapConfig mc;
  mc.cell_size_m = 0.2;
  mc.origin_world = Eigen::Vector3d(500000.123, 4000000.456, 12.5);
  ElevationMap map(mc);
  CloudIntegrationConfig ic;
  ic.noise_a_m = 0.01;
  IntegrateCloud(map, cloud, Pose(Eigen::Translation3d(*mc.origin_world)), 1.5e9, ic);
  const ElevationMap back = ElevationMapFromGrids(ElevationMapToGrids(map));
  EXPECT_EQ(back.cell_size_m(), map.cell_size_m());
  EXPECT_EQ(back.origin_world(), map.origin_world());
  ASSERT_EQ(back.size(), map.size());
  for (size_t q = 0; q < map.size(); ++q) {
    const ElevationCell* c = back.Find(map.keys()[q]);
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(std::memcmp(c, &map.cells()[q], sizeof(ElevationCell)), 0);
  }
}

TEST(ElevationMap, BadInputIsRejectedOrDropped) {
  EXPECT_THROW(ElevationMap(ElevationMapConfig{-1.0, {}, "m"}), Error);
  ElevationMap map;
  PointCloud cloud;
  cloud.points.emplace_back(NAN, 0, 0);
  cloud.points.emplace_back(1e12, 0, 0);  // beyond the 2^30-cell index range
  cloud.points.emplace_back(0.05, 0.05, 1.0);
  const auto stats = IntegrateCloud(map, cloud, Pose::Identity(), 0.0);
  EXPECT_EQ(stats.points_fused, 1u);
  EXPECT_EQ(stats.points_dropped, 2u);
  Pose bad = Pose::Identity();
  bad.translation().x() = NAN;
  EXPECT_THROW(IntegrateCloud(map, cloud, bad, 0.0), Error);
  CloudIntegrationConfig ic;
  ic.noise_b = -1.0;
  EXPECT_THROW(IntegrateCloud(map, cloud, Pose::Identity(), 0.0, ic), Error);
}

}  // namespace
}  // namespace voxfuse
