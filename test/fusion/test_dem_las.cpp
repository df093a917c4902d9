// Real airborne lidar: a DEM of class-2 ground points predicts held-out ground points, vs a per-cell mean.
#include <voxfuse/fusion/elevation_grids.hpp>
#include <voxfuse/fusion/elevation_integration.hpp>
#include <voxfuse/io/dem_io.hpp>
#include <voxfuse/io/las.hpp>

#include <test_data.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <unordered_map>

namespace voxfuse {
namespace {

/// Metrics go to the test's record (`--gtest_output=xml`), not to the log of passing runs.
void RecordMetric(const std::string& key, double value) {
  std::ostringstream text;
  text.precision(9);  // counts print exactly, metrics to 9 digits
  text << value;
  ::testing::Test::RecordProperty(key, text.str());
}

constexpr const char* kTile = "aerial_lidar_las/file_with_both_wkt_and_geotiff_vlrs.las";

TEST(DemLas, GroundDemPredictsHeldOutPointsNoWorseThanCellMean) {
  VOXFUSE_REQUIRE_DATA(kTile);
  const io::LasCloud las = io::ReadLas(test::DataPath(kTile));
  ASSERT_EQ(las.size(), 25408u);        // SOURCE.md
  std::vector<Eigen::Vector3d> ground;  // world coordinates (metres, projected CRS)
  for (size_t q = 0; q < las.size(); ++q)
    if (las.classification[q] == 2) ground.push_back(las.origin + las.points[q]);
  ASSERT_GT(ground.size(), 2000u);
  std::vector<size_t> order(ground.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937(2024));
  const size_t n_train = ground.size() * 8 / 10;

  const double cell = 1.0;
  ElevationMapConfig mc;
  mc.cell_size_m = cell;
  mc.origin_world = Eigen::Vector3d(std::floor(las.origin.x()), std::floor(las.origin.y()), std::floor(las.origin.z()));
  ElevationMap dem(mc);
  PointCloud train;  // relative to the map origin, placed by a pure translation (exact in double)
  for (size_t q = 0; q < n_train; ++q) train.points.push_back(ground[order[q]] - *mc.origin_world);
  IntegrateCloud(dem, train, Pose(Eigen::Translation3d(*mc.origin_world)), 0.0);

  // Baseline: plain mean of the training points of the containing cell.
  std::unordered_map<std::int64_t, std::pair<double, int>> mean;
  const auto key_of = [&](const Eigen::Vector3d& p) {
    const auto i = static_cast<std::int64_t>(std::floor((p.x() - mc.origin_world->x()) / cell));
    const auto j = static_cast<std::int64_t>(std::floor((p.y() - mc.origin_world->y()) / cell));
    return i * 1000003 + j;
  };
  for (size_t q = 0; q < n_train; ++q) {
    auto& m = mean[key_of(ground[order[q]])];
    m.first += ground[order[q]].z();
    ++m.second;
  }
  double se_dem = 0, se_mean = 0, se_nearest = 0;
  size_t n_test = 0, n_missing = 0;
  for (size_t q = n_train; q < ground.size(); ++q) {
    const Eigen::Vector3d& p = ground[order[q]];
    const auto it = mean.find(key_of(p));
    const auto z = dem.SampleWorld(p.x(), p.y());
    ASSERT_EQ(it != mean.end(), z.has_value());  // same cells observed by both
    if (!z) {
      ++n_missing;
      continue;
    }
    se_dem += (*z - p.z()) * (*z - p.z());
    const auto zn = dem.ElevationWorld(*dem.CellOfLocal(p.x() - mc.origin_world->x(), p.y() - mc.origin_world->y()));
    se_nearest += (*zn - p.z()) * (*zn - p.z());
    const double zm = it->second.first / it->second.second;
    se_mean += (zm - p.z()) * (zm - p.z());
    ++n_test;
  }
  const double rmse_dem = std::sqrt(se_dem / n_test), rmse_mean = std::sqrt(se_mean / n_test);
  RecordMetric("ground_points", static_cast<double>(ground.size()));
  RecordMetric("train_points", static_cast<double>(n_train));
  RecordMetric("held_out_in_observed_cells", static_cast<double>(n_test));
  RecordMetric("held_out_in_empty_cells", static_cast<double>(n_missing));
  RecordMetric("rmse_dem_bilinear", rmse_dem);  // in the tile's units (US survey feet)
  RecordMetric("rmse_dem_nearest_cell", std::sqrt(se_nearest / n_test));
  RecordMetric("rmse_cell_mean", rmse_mean);
  RecordMetric("epsg", las.header.epsg);
  EXPECT_GT(n_test, (ground.size() - n_train) * 9 / 10);
  EXPECT_LE(rmse_dem, rmse_mean);
  EXPECT_LT(rmse_dem, 0.5);  // a 1 m ground DEM of gentle terrain: decimetres, not metres

  // Georeferencing end to end: the GeoTIFF corner is the map cell corner in world metres, to the millimetre.
  const io::DemRaster raster = io::DemRasterFromGrids(ElevationMapToGrids(dem), las.header.epsg);
  const CellBounds b = dem.Bounds();
  EXPECT_NEAR(raster.raster.top_left_x, mc.origin_world->x() + b.i_min * cell, 1e-3);
  EXPECT_NEAR(raster.raster.top_left_y, mc.origin_world->y() + (b.j_max + 1) * cell, 1e-3);
  EXPECT_GT(raster.raster.top_left_x, 2445179.0);  // SOURCE.md: x 2445180..2445240
  EXPECT_LT(raster.raster.top_left_x, 2445181.0);
}

}  // namespace
}  // namespace voxfuse
