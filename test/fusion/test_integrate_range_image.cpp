// IntegrateRangeImage against ground truth: the simulator's lidar as an organised image (mesh accuracy and
// coverage in the room), agreement with IntegrateScan on the same returns, exact values with azimuth wrap,
// multiple returns, colour, determinism and bad input.
#include <voxfuse/core/error.hpp>
#include <voxfuse/core/mesh.hpp>
#include <voxfuse/fusion/integrate.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <gtest/gtest.h>

#include <cmath>

#include "fusion_truth.hpp"

namespace voxfuse {
namespace {

/// The organised image of a simulated scan: ScanLidar's exact beam directions put each return in its
/// (beam, step) bin.
LidarRangeImage Organise(const PointCloud& scan, const sim::LidarConfig& lidar) {
  LidarRangeImage img;
  img.rows = lidar.beams, img.cols = lidar.azimuth_steps;
  img.range_m.assign(static_cast<size_t>(img.rows) * img.cols, 0.0f);
  const double del = (lidar.max_elevation_deg - lidar.min_elevation_deg) / (lidar.beams - 1);
  for (int b = 0; b < lidar.beams; ++b) img.beam_elevation_deg.push_back(lidar.min_elevation_deg + del * b);
  for (const auto& p : scan.points) {
    const double r = p.norm();
    const int b = static_cast<int>(std::lround((std::asin(p.z() / r) * 180.0 / M_PI - lidar.min_elevation_deg) / del));
    int a = static_cast<int>(std::lround(std::atan2(p.y(), p.x()) / (2.0 * M_PI) * lidar.azimuth_steps));
    a = (a % img.cols + img.cols) % img.cols;
    img.range_m[static_cast<size_t>(b) * img.cols + a] = static_cast<float>(r);
  }
  return img;
}

TEST(IntegrateRangeImage, RoomMeshAccurateAndHitsCovered) {
  const sim::Scene scene = sim::MakeRoomScene(7);
  const double voxel = 0.04;
  sim::LidarConfig lidar;
  lidar.noise_sigma_m = 0.01;
  lidar.min_range_m = 0.1;
  lidar.max_range_m = 10.0;
  ScanIntegrationConfig config;
  config.min_range_m = 0.1;
  Volume volume({voxel, 3 * voxel});
  std::vector<Eigen::Vector3d> truth;
  for (const Pose& T : test::RoomLidarPoses()) {
    const PointCloud scan = sim::ScanLidar(scene, lidar, T, 3);
    const IntegrationStats stats = IntegrateRangeImage(volume, Organise(scan, lidar), T, config);
    EXPECT_EQ(stats.points, scan.size());
    sim::LidarConfig exact = lidar;
    exact.noise_sigma_m = 0.0;
    const PointCloud hits = sim::ScanLidar(scene, exact, T);
    for (size_t i = 0; i < hits.size(); i += 37) truth.push_back(T * hits.points[i]);
  }
  const TriangleMesh mesh = ExtractMesh(volume);
  ASSERT_GT(mesh.vertices.size(), 1000u);
  const double mean_err = test::MeanVertexErrorVox(mesh, scene, voxel);
  const double covered = test::CoveredFraction(volume, truth);
  std::printf("[range image room] mean |sdf| %.3f vox, covered %.4f of %zu hits\n", mean_err, covered, truth.size());
  EXPECT_LE(mean_err, 0.3);   // issue's bar: mesh within 0.3 voxel of the true surface on average
  EXPECT_GE(covered, 0.95);   // issue's bar: 95% of the observed true surface within one voxel of the mesh
}

TEST(IntegrateRangeImage, AgreesWithUnorganisedScanOfTheSameReturns) {
  // IntegrateScan estimates the layout (64 rings, 2048 steps, phase) from the points; when it finds the
  // simulator's layout, both paths fuse the same bins and agree to float rounding.
  const sim::Scene scene = sim::MakeRoomScene(5);
  sim::LidarConfig lidar;
  const Pose T = test::RoomLidarPoses()[1];
  const PointCloud scan = sim::ScanLidar(scene, lidar, T);
  Volume a({0.05, 0.15}), b({0.05, 0.15});
  IntegrateScan(a, scan, T);
  IntegrateRangeImage(b, Organise(scan, lidar), T);
  auto acc = b.tsdf().getConstAccessor();
  size_t same = 0, total = 0;
  for (auto it = a.tsdf().cbeginValueOn(); it; ++it, ++total) {
    float v = 0.0f;
    if (acc.probeValue(it.getCoord(), v) && std::abs(v - *it) < 1e-5f) ++same;
  }
  std::printf("scan vs range image: %zu of %zu voxels agree (%zu in the image map)\n", same, total,
              b.ActiveVoxelCount());
  ASSERT_GT(total, 10000u);
  // Voxels within float rounding of a bin boundary may pick the neighbouring bin: allow 0.5%.
  EXPECT_GE(static_cast<double>(same), 0.995 * total);
  EXPECT_NEAR(static_cast<double>(b.ActiveVoxelCount()), static_cast<double>(total), 0.005 * total);
}

TEST(IntegrateRangeImage, ExactValuesAcrossTheAzimuthWrap) {
  // Four 10-degree columns centred on 165, 175, 185 (= -175) and 195 degrees, one beam at elevation 0: a
  // return of 2.01 m in column 2 lies along azimuth -175 degrees.
  LidarRangeImage img;
  img.rows = 1, img.cols = 4;
  img.beam_elevation_deg = {0.0};
  img.azimuth_start_deg = 165.0, img.azimuth_step_deg = 10.0;
  img.range_m = {0.0f, NAN, 2.01f, 0.0f};
  Volume volume({0.05, 0.15});
  const double az = -175.0 * M_PI / 180.0;
  Pose T = Pose::Identity();
  // Rotate the sensor so that azimuth -175 degrees points along world +x: the ray runs through voxel centres.
  T.linear() = Eigen::AngleAxisd(-az, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const IntegrationStats stats = IntegrateRangeImage(volume, img, T);
  EXPECT_EQ(stats.points, 1u);
  auto acc = volume.tsdf().getConstAccessor();
  for (int i = 38; i <= 43; ++i) {  // sdf = 2.01 - x within +-0.15 m
    float v = 0.0f;
    ASSERT_TRUE(acc.probeValue(openvdb::Coord(i, 0, 0), v)) << i;
    EXPECT_NEAR(v, 2.01 - 0.05 * i, 1e-5);
  }
  EXPECT_FALSE(acc.isValueOn(openvdb::Coord(37, 0, 0)));  // sdf 0.16 > truncation, no carving
  EXPECT_FALSE(acc.isValueOn(openvdb::Coord(44, 0, 0)));  // sdf -0.19 < -truncation
  // Projective: off-axis voxels inside the bin (within 5 degrees of azimuth, 0 elevation +-5 deg for a single
  // beam) get their own range: voxel (40, 3, 0) at 4.3 degrees has sdf 2.01 - |(2.0, 0.15, 0)|.
  float v = 0.0f;
  ASSERT_TRUE(acc.probeValue(openvdb::Coord(40, 3, 0), v));
  EXPECT_NEAR(v, 2.01 - std::hypot(2.0, 0.15), 1e-5);
  // Voxel (40, 4, 0) at 5.7 degrees lies in column 3 (no return) but within half a voxel diagonal (4.3 cm)
  // of column 2's edge at 5 degrees: it takes column 2, as a ray through its cell would. (40, 5, 0) at 7.1
  // degrees is 7 cm off: left alone.
  ASSERT_TRUE(acc.probeValue(openvdb::Coord(40, 4, 0), v));
  EXPECT_NEAR(v, 2.01 - std::hypot(2.0, 0.2), 1e-5);
  EXPECT_FALSE(acc.isValueOn(openvdb::Coord(40, 5, 0)));
}

TEST(IntegrateScan, NearestOfSeveralReturnsWins) {
  // Two returns along one beam (a thin object at 1 m in front of a wall at 2 m): the far one would carve
  // through the near surface, so only the near one is fused.
  PointCloud scan;
  scan.points = {{2.0, 0.0, 0.0}, {1.0, 0.0, 0.0}};
  Volume volume({0.05, 0.15});
  IntegrateScan(volume, scan, Pose::Identity());
  auto acc = volume.tsdf().getConstAccessor();
  EXPECT_NEAR(acc.getValue(openvdb::Coord(20, 0, 0)), 0.0, 1e-6);
  EXPECT_FALSE(acc.isValueOn(openvdb::Coord(40, 0, 0)));
}

TEST(IntegrateRangeImage, ColourOfTheReturnIsFused) {
  LidarRangeImage img;
  img.rows = 2, img.cols = 360;
  img.beam_elevation_deg = {1.0, -1.0};  // decreasing rows are accepted
  img.range_m.assign(720, 0.0f);
  img.colors.assign(720, Eigen::Vector3f(0.2f, 0.4f, 0.6f));
  img.range_m[1 * 360 + 0] = 3.0f;  // beam -1 degree, azimuth 0
  ScanIntegrationConfig config;
  config.integrate_color = true;
  Volume volume({0.05, 0.15});
  IntegrateRangeImage(volume, img, Pose::Identity(), config);
  ASSERT_NE(volume.color(), nullptr);
  const openvdb::Coord c(60, 0, -1);  // (3.0, 0, -0.05): 0.95 degrees down
  ASSERT_TRUE(volume.tsdf().getConstAccessor().isValueOn(c));
  const openvdb::Vec3f rgb = volume.color()->getConstAccessor().getValue(c);
  EXPECT_NEAR(rgb.x(), 0.2f, 1e-6);
  EXPECT_NEAR(rgb.z(), 0.6f, 1e-6);
  EXPECT_FALSE(volume.tsdf().getConstAccessor().isValueOn(openvdb::Coord(60, 0, 2)));  // +1.9 degrees: no return
}

TEST(IntegrateRangeImage, DeterministicAcrossThreadCounts) {
  const sim::Scene scene = sim::MakeRoomScene(5);
  sim::LidarConfig lidar;
  lidar.azimuth_steps = 1024;
  Volume a({0.05, 0.15}), b({0.05, 0.15});
  for (const Pose& T : test::RoomLidarPoses()) {
    const LidarRangeImage img = Organise(sim::ScanLidar(scene, lidar, T), lidar);
    ScanIntegrationConfig config;
    config.weighting = Weighting::kLinearDropoff;
    config.space_carving = true;
    config.num_threads = 1;
    IntegrateRangeImage(a, img, T, config);
    config.num_threads = 2;
    IntegrateRangeImage(b, img, T, config);
  }
  EXPECT_GT(a.ActiveVoxelCount(), 10000u);
  EXPECT_TRUE(test::SameGrids(a, b));
}

TEST(IntegrateRangeImage, BadInputThrowsAndLeavesVolumeUntouched) {
  LidarRangeImage good;
  good.rows = 2, good.cols = 4;
  good.beam_elevation_deg = {-1.0, 1.0};
  good.range_m.assign(8, 2.0f);
  Volume volume({0.05, 0.15});
  IntegrateRangeImage(volume, good, Pose::Identity());
  const size_t active = volume.ActiveVoxelCount();
  ASSERT_GT(active, 0u);
  LidarRangeImage bad = good;
  bad.range_m.pop_back();  // size mismatch
  EXPECT_THROW(IntegrateRangeImage(volume, bad, Pose::Identity()), Error);
  bad = good;
  bad.beam_elevation_deg = {1.0, 1.0};  // not strictly monotonic
  EXPECT_THROW(IntegrateRangeImage(volume, bad, Pose::Identity()), Error);
  bad = good;
  bad.beam_elevation_deg = {-1.0, 95.0};  // beyond the pole
  EXPECT_THROW(IntegrateRangeImage(volume, bad, Pose::Identity()), Error);
  bad = good;
  bad.azimuth_step_deg = 100.0;  // 4 x 100 > 360 degrees
  EXPECT_THROW(IntegrateRangeImage(volume, bad, Pose::Identity()), Error);
  ScanIntegrationConfig color;
  color.integrate_color = true;  // but no colours
  EXPECT_THROW(IntegrateRangeImage(volume, good, Pose::Identity(), color), Error);
  bad = good;
  bad.range_m[3] = 1e9f;  // beyond the index range
  ScanIntegrationConfig wide;
  wide.max_range_m = 1e10;
  EXPECT_THROW(IntegrateRangeImage(volume, bad, Pose::Identity(), wide), Error);
  EXPECT_EQ(volume.ActiveVoxelCount(), active);
}

}  // namespace
}  // namespace voxfuse
