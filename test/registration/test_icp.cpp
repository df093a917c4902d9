// Cloud ICP: simulated lidar scans with exact relative poses, then the real bunny and lidar pairs.
#include <voxfuse/core/error.hpp>
#include <voxfuse/registration/cloud_prep.hpp>
#include <voxfuse/registration/gauss_newton.hpp>
#include <voxfuse/registration/icp.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

namespace voxfuse {
namespace {

double RotationErrorDeg(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd((a.inverse() * b).rotation()).angle() * 180.0 / M_PI;
}

class SimulatedScanPair : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_ = sim::MakeRoomScene(3);
    sim::LidarConfig lc;
    lc.beams = 32;
    lc.azimuth_steps = 720;
    lc.min_elevation_deg = -30;
    lc.max_elevation_deg = 30;
    lc.noise_sigma_m = 0.002;
    T_world_target_ = Pose::Identity();
    T_world_target_.translation() = Eigen::Vector3d(0.2, -0.1, 1.2);
    Vector6d d;
    d << 0.12, -0.08, 0.03, 0.01, -0.02, 0.07;  // 15 cm and 4.3 deg apart
    T_world_source_ = ExpSe3(d) * T_world_target_;
    target_ = sim::ScanLidar(scene_, lc, T_world_target_, 0);
    source_ = sim::ScanLidar(scene_, lc, T_world_source_, 1);
    target_.T_cloud_sensor = Pose::Identity();  // points are in the sensor frame
    T_target_source_ = T_world_target_.inverse() * T_world_source_;
  }
  sim::Scene scene_;
  Pose T_world_target_, T_world_source_, T_target_source_;
  PointCloud source_, target_;
};

TEST_F(SimulatedScanPair, PointToPlaneRecoversTheRelativePose) {
  IcpPointToPlaneConfig c;
  c.max_correspondence_distance_m = 0.5;
  c.final_correspondence_distance_m = 0.05;
  const RegistrationResult r = IcpPointToPlane(source_, target_, Pose::Identity(), c);
  EXPECT_TRUE(r.converged);
  // 2 mm range noise over ~20k correspondences: the estimate is far better than a few mm / 0.1 deg.
  EXPECT_LT((r.T_target_source.translation() - T_target_source_.translation()).norm(), 0.005);
  EXPECT_LT(RotationErrorDeg(r.T_target_source, T_target_source_), 0.1);
  EXPECT_LT(r.score, 0.01);
}

TEST_F(SimulatedScanPair, SymmetricAndPlaneToPlaneObjectivesRecoverTheRelativePose) {
  source_.T_cloud_sensor = Pose::Identity();  // source normals are oriented to the source sensor
  for (PlaneObjective objective : {PlaneObjective::kSymmetric, PlaneObjective::kPlaneToPlane}) {
    IcpPointToPlaneConfig c;
    c.max_correspondence_distance_m = 0.5;
    c.final_correspondence_distance_m = 0.05;
    c.plane_objective = objective;
    const RegistrationResult r = IcpPointToPlane(source_, target_, Pose::Identity(), c);
    EXPECT_TRUE(r.converged);
    // Same bar as point-to-plane: 2 mm noise over ~20k correspondences.
    EXPECT_LT((r.T_target_source.translation() - T_target_source_.translation()).norm(), 0.005);
    EXPECT_LT(RotationErrorDeg(r.T_target_source, T_target_source_), 0.1);
  }
}

TEST_F(SimulatedScanPair, PointToPointRecoversTheRelativePose) {
  // Point-to-point is exact only when the points correspond (it is biased by the different sampling of two
  // scans), so the source is every 3rd target point moved by the inverse pose, with 1 mm jitter.
  PointCloud source;
  std::mt19937 rng(9);
  std::normal_distribution<double> jitter(0.0, 0.001);
  const Pose T_source_target = T_target_source_.inverse();
  for (size_t i = 0; i < target_.size(); i += 3)
    source.points.push_back(T_source_target * target_.points[i] +
                            Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng)));
  // Point-to-point crawls along the sparse lidar rings from far away, so it starts 2 cm / 1 deg off the truth.
  Vector6d offset;
  offset << 0.015, -0.01, 0.008, 0.01, 0.008, -0.012;
  IcpPointToPointConfig c;
  c.max_correspondence_distance_m = 0.1;
  c.final_correspondence_distance_m = 0.02;
  c.max_iterations = 200;
  const RegistrationResult r = IcpPointToPoint(source, target_, ExpSe3(offset) * T_target_source_, c);
  EXPECT_TRUE(r.converged);
  // 1 mm jitter averaged over ~8k pairs: within 2 mm and 0.05 deg.
  EXPECT_LT((r.T_target_source.translation() - T_target_source_.translation()).norm(), 0.002);
  EXPECT_LT(RotationErrorDeg(r.T_target_source, T_target_source_), 0.05);
  EXPECT_NEAR(r.score, 0.0016, 0.001);  // mean |3D Gaussian(1 mm)| = 1.6 mm
}

TEST_F(SimulatedScanPair, IsDeterministicForAnyThreadCount) {
  IcpPointToPlaneConfig c1, c2;
  c1.num_threads = 1;
  c2.num_threads = 2;
  const auto a = IcpPointToPlane(source_, target_, Pose::Identity(), c1);
  const auto b = IcpPointToPlane(source_, target_, Pose::Identity(), c2);
  EXPECT_TRUE(a.T_target_source.matrix() == b.T_target_source.matrix());
  EXPECT_EQ(a.iterations, b.iterations);
}

TEST_F(SimulatedScanPair, BothCloudsDownsampledAndCroppedStillRecoverThePoseAndReportTheirStages) {
  IcpPointToPlaneConfig c;
  c.max_correspondence_distance_m = 0.5;
  c.final_correspondence_distance_m = 0.05;
  c.source_voxel_m = c.target_voxel_m = 0.03;  // a few cm: planes stay well sampled in a room
  c.min_range_m = 0.3;
  const RegistrationResult r = IcpPointToPlane(source_, target_, Pose::Identity(), c);
  EXPECT_TRUE(r.converged);
  // Centroids of 3 cm voxels average the 2 mm noise further: the same bar as the full clouds.
  EXPECT_LT((r.T_target_source.translation() - T_target_source_.translation()).norm(), 0.005);
  EXPECT_LT(RotationErrorDeg(r.T_target_source, T_target_source_), 0.1);
  std::vector<std::string> names;
  for (const auto& [name, seconds] : r.seconds_by_stage) {
    names.push_back(name);
    EXPECT_GE(seconds, 0.0) << name;
  }
  // Nothing derived (both distances set), crop fused into the downsampling, planes computed lazily.
  EXPECT_EQ(names, (std::vector<std::string>{"downsample", "kdtree", "correspondences", "planes", "solve"}));
}

TEST(VoxelDownsample, CropInTheSamePassEqualsCropThenDownsample) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  PointCloud cloud;
  cloud.T_cloud_sensor = Pose::Identity();
  cloud.T_cloud_sensor->translation() = Eigen::Vector3d(0.5, 0.0, 0.0);
  for (int i = 0; i < 5000; ++i) cloud.points.emplace_back(u(rng), u(rng), u(rng));
  cloud.points.emplace_back(std::nan(""), 0.0, 0.0);  // dropped by both
  const PointCloud fused = VoxelDownsample(cloud, 0.25, 1.0);
  const PointCloud reference = VoxelDownsample(CropNearSensor(cloud, 1.0), 0.25);
  ASSERT_EQ(fused.size(), reference.size());
  for (size_t i = 0; i < fused.size(); ++i) EXPECT_EQ(fused.points[i], reference.points[i]) << i;  // same sums
  // A tiny voxel over a wide cloud needs more than 21 bits per axis: the wide-key path, same rule.
  const PointCloud fine = VoxelDownsample(cloud, 1e-6);
  EXPECT_EQ(fine.size(), cloud.size() - 1);
  for (size_t i = 1; i < fine.size(); ++i)  // x-major order of the voxels
    EXPECT_LE(std::floor(fine.points[i - 1].x() / 1e-6), std::floor(fine.points[i].x() / 1e-6));
  EXPECT_THROW(VoxelDownsample(cloud, 0.1, -1.0), Error);
}

TEST(Icp, EmptyInputReturnsTheInitialPose) {
  PointCloud empty, one;
  one.points = {{1, 2, 3}};
  Pose init = Pose::Identity();
  init.translation() = Eigen::Vector3d(1, 0, 0);
  const auto r = IcpPointToPlane(empty, one, init);
  EXPECT_EQ(r.points_used, 0u);
  EXPECT_TRUE(r.T_target_source.isApprox(init));
  IcpPointToPointConfig bad;
  bad.max_correspondence_distance_m = -1;
  EXPECT_THROW(IcpPointToPoint(one, one, init, bad), Error);
}

TEST(DeriveIcpDefaults, FillsUnsetDistancesFromSamplingRadiusAndExtent) {
  // A 1 m x 0.5 m grid at 1 cm: the 8th nearest neighbour of an inner point is a diagonal one, sqrt(2) cm away;
  // the bounding-box diagonal is sqrt(1.25) m.
  PointCloud grid;
  for (int i = 0; i <= 100; ++i)
    for (int j = 0; j <= 50; ++j) grid.points.push_back(Eigen::Vector3d(0.01 * i, 0.01 * j, 0.0));
  IcpPointToPlaneConfig c;
  const IcpDerivedDefaults d = DeriveIcpDefaults(grid, grid, c);
  const double s = 0.01 * std::sqrt(2.0);
  EXPECT_NEAR(d.sampling_radius_m, s, 1e-9);
  EXPECT_NEAR(d.extent_m, std::sqrt(1.25), 1e-9);
  EXPECT_NEAR(c.final_correspondence_distance_m, s, 1e-9);
  EXPECT_NEAR(c.max_correspondence_distance_m, 0.1 * std::sqrt(1.25), 1e-9);  // a tenth of the extent < 20 s
  EXPECT_NEAR(c.normal_radius_m, 4.0 * c.max_correspondence_distance_m, 1e-12);
  ASSERT_EQ(d.filled.size(), 3u);
  EXPECT_EQ(d.filled[0].first, "final_correspondence_distance_m");
  // Set fields are kept; a set first distance below the derived final lowers the final to it.
  IcpPointToPlaneConfig set;
  set.max_correspondence_distance_m = 0.01;
  const IcpDerivedDefaults d2 = DeriveIcpDefaults(grid, grid, set);
  EXPECT_EQ(set.max_correspondence_distance_m, 0.01);
  EXPECT_EQ(set.final_correspondence_distance_m, 0.01);
  EXPECT_EQ(d2.filled.size(), 2u);  // final and normal radius
  // A long line at 1 cm: 8th neighbour 4 cm away, so 20 s = 0.8 m caps the tenth of its 100 m extent.
  PointCloud line;
  for (int i = 0; i <= 10000; ++i) line.points.push_back(Eigen::Vector3d(0.01 * i, 0.0, 0.0));
  IcpPointToPointConfig p;
  DeriveIcpDefaults(line, line, p);
  EXPECT_NEAR(p.max_correspondence_distance_m, 0.8, 1e-9);
  // Too few points: nothing derived, and ICP returns the initial pose.
  PointCloud one;
  one.points = {{1, 2, 3}};
  IcpPointToPointConfig q;
  EXPECT_TRUE(DeriveIcpDefaults(one, one, q).filled.empty());
  EXPECT_EQ(IcpPointToPoint(one, one, Pose::Identity(), q).points_used, 0u);
}

TEST(Icp, PrebuiltTreeOverloadNeedsBothDistances) {
  PointCloud t;
  t.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  t.normals.assign(3, Eigen::Vector3d(0, 0, 1));
  const KdTree tree(t.points);
  EXPECT_THROW(IcpPointToPlane(t.points, t, tree, Pose::Identity(), IcpConfig{}), Error);
}

}  // namespace
}  // namespace voxfuse
