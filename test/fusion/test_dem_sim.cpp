// DEMs of the simulator terrain (exact height field, rocks and a wall) scanned by the virtual lidar.
#include <voxfuse/fusion/dem_from_volume.hpp>
#include <voxfuse/fusion/elevation_features.hpp>
#include <voxfuse/fusion/elevation_integration.hpp>
#include <voxfuse/fusion/integrate_scan.hpp>
#include <voxfuse/sim/scene.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>

namespace voxfuse {
namespace {

/// Metrics go to the test's record (`--gtest_output=xml`), not to the log of passing runs.
void RecordMetric(const std::string& key, double value) {
  std::ostringstream text;
  text.precision(9);  // counts print exactly, metrics to 9 digits
  text << value;
  ::testing::Test::RecordProperty(key, text.str());
}

constexpr double kWallX = 8.0, kWallHalfThickness = 0.15, kWallHeight = 1.0, kLidarNoise = 0.01;

struct Survey {
  sim::Scene scene;
  std::vector<Pose> T_world_sensor;
  std::vector<PointCloud> scans;
};

/// Six lidar revolutions along a path towards the wall, the sensor 1.8 m above the ground.
const Survey& TerrainSurvey() {
  static const Survey survey = [] {
    Survey s;
    sim::TerrainSceneConfig tc;
    tc.wall_x_m = kWallX;
    tc.wall_height_m = kWallHeight;
    s.scene = sim::MakeTerrainScene(11, tc);
    sim::LidarConfig lc;
    lc.beams = 32;
    lc.azimuth_steps = 1024;
    lc.max_range_m = 20.0;
    lc.noise_sigma_m = kLidarNoise;
    for (int k = 0; k < 6; ++k) {
      const double x = -4.0 + 2.0 * k, y = (k % 2 ? 1.5 : -1.5);
      Pose T = Pose::Identity();
      T.rotate(Eigen::AngleAxisd(0.2 * k, Eigen::Vector3d::UnitZ()));
      T.translation() = Eigen::Vector3d(x, y, sim::TerrainHeight(s.scene, x, y) + 1.8);
      s.T_world_sensor.push_back(T);
      s.scans.push_back(sim::ScanLidar(s.scene, lc, T, static_cast<std::uint32_t>(k)));
    }
    return s;
  }();
  return survey;
}

ElevationMap BuildDem(const Survey& s, double cell_m, const std::vector<Pose>& poses,
                      std::optional<Eigen::Vector3d> origin = Eigen::Vector3d::Zero()) {
  ElevationMapConfig mc;
  mc.cell_size_m = cell_m;
  mc.origin_world = origin;
  ElevationMap map(mc);
  for (size_t k = 0; k < s.scans.size(); ++k) IntegrateCloud(map, s.scans[k], poses[k], static_cast<double>(k));
  return map;
}

/// True when the exact height jumps by more than one cell size inside the cell (a vertical face or overhang):
/// there the DEM value of the cell is not defined by a single height.
/// Cells whose neighbourhood lies on the 40 m terrain (its skirt beyond has no height).
bool OnTerrain(const Eigen::Vector2d& c, double cell) { return c.cwiseAbs().maxCoeff() + cell < 20.0; }

bool Discontinuous(const sim::Scene& scene, const Eigen::Vector2d& c, double cell) {
  double lo = 1e9, hi = -1e9;
  for (int a = -1; a <= 1; ++a)
    for (int b = -1; b <= 1; ++b) {
      const double h = sim::TerrainHeight(scene, c.x() + 0.5 * a * cell, c.y() + 0.5 * b * cell);
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
  return hi - lo > cell;
}

TEST(DemSimulator, ElevationRmseWithinQuarterCellPlusNoise) {
  const Survey& s = TerrainSurvey();
  for (double cell : {0.2, 0.5}) {
    const ElevationMap map = BuildDem(s, cell, s.T_world_sensor);
    double se_all = 0, se_cont = 0;
    size_t n_all = 0, n_cont = 0;
    for (size_t q = 0; q < map.size(); ++q) {
      const Eigen::Vector2d c = map.CellCenterWorld(map.keys()[q]);
      if (!OnTerrain(c, cell)) continue;
      const double e = *map.ElevationWorld(map.keys()[q]) - sim::TerrainHeight(s.scene, c.x(), c.y());
      se_all += e * e;
      ++n_all;
      if (Discontinuous(s.scene, c, cell)) continue;
      se_cont += e * e;
      ++n_cont;
    }
    const double rmse_all = std::sqrt(se_all / n_all), rmse_cont = std::sqrt(se_cont / n_cont);
    const std::string tag = "cell_" + std::to_string(static_cast<int>(std::lround(cell * 100))) + "cm_";
    RecordMetric(tag + "cells", static_cast<double>(n_all));
    RecordMetric(tag + "rmse_all_m", rmse_all);
    RecordMetric(tag + "cells_off_vertical_faces", static_cast<double>(n_cont));
    RecordMetric(tag + "rmse_off_vertical_faces_m", rmse_cont);
    EXPECT_GT(n_all, static_cast<size_t>(300.0 / (cell * cell)));  // at least ~300 m^2 mapped
    EXPECT_GT(n_cont, n_all * 95 / 100);                           // faces are a thin minority
    EXPECT_LE(rmse_cont, cell / 4 + kLidarNoise);                  // the bound
  }
}

TEST(DemSimulator, WallIsOneStepInOnePlace) {
  const Survey& s = TerrainSurvey();
  const double cell = 0.2;
  const ElevationMap map = BuildDem(s, cell, s.T_world_sensor);
  const std::vector<TerrainFeatures> features = ComputeTerrainFeatures(map);
  // Window around the wall free of rocks (placed >= 2.5 m from it) and inside its 24 m length.
  std::map<int, std::vector<double>> step_x_by_row;
  std::set<int> rows_with_ground;
  for (size_t q = 0; q < map.size(); ++q) {
    const Eigen::Vector2d c = map.CellCenterWorld(map.keys()[q]);
    if (std::abs(c.x() - kWallX) > 2.0 || std::abs(c.y()) > 10.0) continue;
    if (c.x() < kWallX - kWallHalfThickness - 2 * cell && c.x() > kWallX - 1.0)
      rows_with_ground.insert(map.keys()[q].j);
    if (features[q].step_m > 0.5 * kWallHeight) step_x_by_row[map.keys()[q].j].push_back(c.x());
  }
  ASSERT_GT(rows_with_ground.size(), 50u);
  size_t rows_with_step = 0;
  for (const auto& [row, xs] : step_x_by_row) {
    // One place: every high step lies on the wall's near face or top (+-1 cell), none before or behind it.
    for (double x : xs) {
      EXPECT_GE(x, kWallX - kWallHalfThickness - 1.5 * cell) << "row " << row;
      EXPECT_LE(x, kWallX + kWallHalfThickness + 1.5 * cell) << "row " << row;
    }
    // One step: the step cells of a row are contiguous (a single edge, no ghost copy).
    const auto [lo, hi] = std::minmax_element(xs.begin(), xs.end());
    EXPECT_LE(std::lround((*hi - *lo) / cell) + 1, static_cast<long>(xs.size()) + 0) << "row " << row;
    rows_with_step += rows_with_ground.count(row);
  }
  RecordMetric("wall_rows", static_cast<double>(rows_with_ground.size()));
  RecordMetric("wall_rows_with_step", static_cast<double>(rows_with_step));
  EXPECT_GE(rows_with_step, rows_with_ground.size() * 9 / 10);
}

TEST(DemSimulator, PoseNoiseRaisesVarianceWhereScansDisagree) {
  const Survey& s = TerrainSurvey();
  const double cell = 0.2;
  std::mt19937 rng(5);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<Pose> noisy = s.T_world_sensor;
  for (Pose& T : noisy) {  // 3 cm and 0.3 degree per axis, per scan
    const Eigen::Vector3d w(gauss(rng), gauss(rng), gauss(rng));
    T.translation() += 0.03 * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    T.linear() = (Eigen::AngleAxisd(0.3 * M_PI / 180.0 * w.norm(), w.normalized()) * T.linear()).eval();
  }
  const ElevationMap clean = BuildDem(s, cell, s.T_world_sensor);
  const ElevationMap shaken = BuildDem(s, cell, noisy);
  // How many scans saw each cell (exact poses): one scan is self-consistent even with a wrong pose.
  std::map<std::pair<int, int>, int> scans_per_cell;
  for (size_t k = 0; k < s.scans.size(); ++k) {
    ElevationMap single = BuildDem(Survey{s.scene, {s.T_world_sensor[k]}, {s.scans[k]}}, cell, {s.T_world_sensor[k]});
    for (const CellKey& key : single.keys()) ++scans_per_cell[{key.i, key.j}];
  }
  std::vector<double> ratio_single, ratio_multi, ratio_two;
  for (size_t q = 0; q < clean.size(); ++q) {
    const CellKey key = clean.keys()[q];
    const ElevationCell& a = clean.cells()[q];
    const ElevationCell* b = shaken.Find(key);
    if (!b || a.count < 8 || b->count < 8) continue;
    const double ratio = (b->variance_m2 + 1e-6) / (a.variance_m2 + 1e-6);
    const int seen_by = scans_per_cell[{key.i, key.j}];
    (seen_by >= 3 ? ratio_multi : seen_by == 2 ? ratio_two : ratio_single).push_back(ratio);
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  ASSERT_GT(ratio_multi.size(), 500u);
  ASSERT_GT(ratio_single.size(), 100u);
  // Ratio of variances with noisy over exact poses.
  RecordMetric("variance_ratio_median_seen_3_plus", median(ratio_multi));
  RecordMetric("cells_seen_3_plus", static_cast<double>(ratio_multi.size()));
  RecordMetric("variance_ratio_median_seen_once", median(ratio_single));
  RecordMetric("cells_seen_once", static_cast<double>(ratio_single.size()));
  EXPECT_GT(median(ratio_multi), 2.0);   // inconsistent scans spread each cell's heights
  EXPECT_LT(median(ratio_single), 1.5);  // a single scan stays consistent with itself
}

TEST(DemSimulator, DemFromVolumeAgreesWithDirectDemWithinOneVoxel) {
  const Survey& s = TerrainSurvey();
  VolumeConfig vc;
  vc.voxel_size_m = 0.1;
  vc.truncation_m = 0.3;
  Volume volume(vc);
  ScanIntegrationConfig sc;
  sc.max_range_m = 20.0;
  for (size_t k = 0; k < s.scans.size(); ++k) IntegrateScan(volume, s.scans[k], s.T_world_sensor[k], sc);
  const ElevationMap from_volume = DemFromVolume(volume, 0.1, 1.0f);
  // Direct DEM on the same cells: DemFromVolume's cells are the voxel columns, origin (-v/2, -v/2).
  const ElevationMap direct = BuildDem(s, 0.1, s.T_world_sensor, Eigen::Vector3d(-0.05, -0.05, 0.0));
  std::vector<double> diff;
  for (size_t q = 0; q < direct.size(); ++q) {
    const CellKey key = direct.keys()[q];
    const Eigen::Vector2d c = direct.CellCenterWorld(key);
    if (!OnTerrain(c, 0.1) || Discontinuous(s.scene, c, 0.1) || direct.cells()[q].count < 2) continue;
    const auto z = from_volume.ElevationWorld(key);
    if (!z) continue;
    diff.push_back(std::abs(*z - *direct.ElevationWorld(key)));
  }
  ASSERT_GT(diff.size(), 5000u);
  std::sort(diff.begin(), diff.end());
  double ss = 0;
  for (double d : diff) ss += d * d;
  const double rms = std::sqrt(ss / diff.size()), p95 = diff[diff.size() * 95 / 100];
  // |volume DEM - direct DEM| over the cells both observe.
  RecordMetric("common_cells", static_cast<double>(diff.size()));
  RecordMetric("volume_vs_direct_rms_m", rms);
  RecordMetric("volume_vs_direct_p95_m", p95);
  RecordMetric("volume_vs_direct_max_m", diff.back());
  EXPECT_LE(rms, vc.voxel_size_m);
  EXPECT_LE(p95, vc.voxel_size_m);
}

}  // namespace
}  // namespace voxfuse
