// ICP on real scans against their reference poses: Stanford bunny (bun.conf) and a lidar pair (relative.txt).
#include "test_data.hpp"

#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>
#include <voxfuse/registration/cloud_prep.hpp>
#include <voxfuse/registration/icp.hpp>

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace voxfuse {
namespace {

double RotationErrorDeg(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd((a.inverse() * b).rotation()).angle() * 180.0 / M_PI;
}

/// T_world_scan of one "bmesh" line of bun.conf. SOURCE.md: q = (qx, qy, qz, qw) and p_world = R(q)^T p + t.
Pose BunnyPose(const std::string& scan) {
  std::ifstream in(test::DataPath("stanford_bunny_scans/bun.conf"));
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string kind, file;
    double t[3], q[4];
    if (!(s >> kind >> file >> t[0] >> t[1] >> t[2] >> q[0] >> q[1] >> q[2] >> q[3])) continue;
    if (kind != "bmesh" || file != scan + ".ply") continue;
    Pose T = Pose::Identity();
    T.linear() = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix().transpose();
    T.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
    return T;
  }
  ADD_FAILURE() << "no bmesh line for " << scan;
  return Pose::Identity();
}

/// Hand-set bunny settings: 2 cm -> 1 mm correspondence distance.
IcpPointToPlaneConfig BunnyConfig() {
  IcpPointToPlaneConfig c;
  c.max_correspondence_distance_m = 0.02;
  c.final_correspondence_distance_m = 0.001;
  c.max_iterations = 100;
  return c;
}

/// Records a pose error as test properties (gtest XML / JSON output) instead of printing it.
void RecordError(const std::string& name, double translation_m, double rotation_deg) {
  ::testing::Test::RecordProperty(name + "_translation_mm", std::to_string(translation_m * 1000.0));
  ::testing::Test::RecordProperty(name + "_rotation_deg", std::to_string(rotation_deg));
}

void CheckBunnyPair(const std::string& source_scan, bool derived) {
  VOXFUSE_REQUIRE_DATA("stanford_bunny_scans/bun.conf");
  const PointCloud target = io::ReadPointCloud(test::DataPath("stanford_bunny_scans/bun000.ply"));
  const PointCloud source = io::ReadPointCloud(test::DataPath("stanford_bunny_scans/" + source_scan + ".ply"));
  const Pose T_truth = BunnyPose("bun000").inverse() * BunnyPose(source_scan);
  const RegistrationResult r =
      IcpPointToPlane(source, target, Pose::Identity(), derived ? IcpPointToPlaneConfig{} : BunnyConfig());
  const double et = (r.T_target_source.translation() - T_truth.translation()).norm();
  const double er = RotationErrorDeg(r.T_target_source, T_truth);
  RecordError(source_scan, et, er);
  EXPECT_LT(et, 0.001);  // the bar: 1 mm
  EXPECT_LT(er, 0.5);    // and 0.5 degree, from identity
}

TEST(IcpRealData, BunnyBun045ToBun000FromIdentity) { CheckBunnyPair("bun045", false); }
TEST(IcpRealData, BunnyBun315ToBun000FromIdentity) { CheckBunnyPair("bun315", false); }
// The same from the defaults alone (distances derived from the clouds' spacing and extent).
TEST(IcpRealData, BunnyBun045ToBun000WithDerivedDefaults) { CheckBunnyPair("bun045", true); }
TEST(IcpRealData, BunnyBun315ToBun000WithDerivedDefaults) { CheckBunnyPair("bun315", true); }

TEST(IcpRealData, LidarPairMatchesReferenceRelativePose) {
  VOXFUSE_REQUIRE_DATA("lidar_pair_fast_gicp/relative.txt");
  const PointCloud target = io::ReadPointCloud(test::DataPath("lidar_pair_fast_gicp/251370668.pcd"));
  const PointCloud source = io::ReadPointCloud(test::DataPath("lidar_pair_fast_gicp/251371071.pcd"));
  const Pose T_reference = io::ReadPoseMatrix(test::DataPath("lidar_pair_fast_gicp/relative.txt"));
  IcpPointToPlaneConfig c;  // hand-set lidar settings
  c.max_correspondence_distance_m = 1.0;
  c.final_correspondence_distance_m = 0.05;
  c.source_voxel_m = 0.05;
  const RegistrationResult r = IcpPointToPlane(source, target, Pose::Identity(), c);
  const double et = (r.T_target_source.translation() - T_reference.translation()).norm();
  const double er = RotationErrorDeg(r.T_target_source, T_reference);
  RecordError("lidar", et, er);
  EXPECT_LT(et, 0.02);  // the bar against the (GICP-derived) reference: 2 cm
  EXPECT_LT(er, 0.2);   // and 0.2 degree
}

TEST(IcpRealData, LidarPairBenchmarkSettingsMatchReference) {
  // The inputs and settings of bench_registration's rows: the raw scans (their ~5000 returns within 1 m of the
  // sensor each, the vehicle, move with it and pull ICP to identity: min_range_m drops them inside the call) and
  // both scans cropped at 1.5 m and voxel-downsampled at 0.1 m; point-to-plane and plane-to-plane from identity.
  VOXFUSE_REQUIRE_DATA("lidar_pair_fast_gicp/relative.txt");
  const PointCloud target = io::ReadPointCloud(test::DataPath("lidar_pair_fast_gicp/251370668.pcd"));
  const PointCloud source = io::ReadPointCloud(test::DataPath("lidar_pair_fast_gicp/251371071.pcd"));
  const Pose T_reference = io::ReadPoseMatrix(test::DataPath("lidar_pair_fast_gicp/relative.txt"));
  const auto down = [](const PointCloud& raw) { return VoxelDownsample(CropNearSensor(raw, 1.5), 0.1); };
  const PointCloud target_down = down(target), source_down = down(source);
  for (bool raw : {true, false}) {
    for (PlaneObjective objective : {PlaneObjective::kPointToPlane, PlaneObjective::kPlaneToPlane}) {
      IcpPointToPlaneConfig c;
      c.max_correspondence_distance_m = 1.0;
      c.final_correspondence_distance_m = 0.25;
      c.min_range_m = 1.5;
      c.plane_objective = objective;
      c.coarse_stride_per_relax = 1.0;
      c.translation_eps_m = c.rotation_eps_rad = 1e-4;
      const RegistrationResult r = raw ? IcpPointToPlane(source, target, Pose::Identity(), c)
                                       : IcpPointToPlane(source_down, target_down, Pose::Identity(), c);
      const double et = (r.T_target_source.translation() - T_reference.translation()).norm();
      const double er = RotationErrorDeg(r.T_target_source, T_reference);
      RecordError(std::string("lidar_bench_") + (raw ? "raw" : "0.1m") +
                      (objective == PlaneObjective::kPointToPlane ? "_point_to_plane" : "_plane_to_plane"),
                  et, er);
      // The bar (2 cm / 0.2 deg); PCL GICP on the 0.1 m inputs lands 1.7 cm / 0.24 deg from the reference.
      EXPECT_LT(et, 0.02);
      EXPECT_LT(er, 0.2);
    }
  }
}

TEST(IcpRealData, LidarPairCliLidarSettingsMatchReference) {
  // `voxfuse register --lidar`: both clouds at 0.1 m, ego returns within 1.5 m dropped, 1 m -> 0.1 m, steps
  // stop below 1 mm x (stage / final distance) and 1e-3 rad x the same (small_gicp's own stopping rule).
  VOXFUSE_REQUIRE_DATA("lidar_pair_fast_gicp/relative.txt");
  const PointCloud target = io::ReadPointCloud(test::DataPath("lidar_pair_fast_gicp/251370668.pcd"));
  const PointCloud source = io::ReadPointCloud(test::DataPath("lidar_pair_fast_gicp/251371071.pcd"));
  const Pose T_reference = io::ReadPoseMatrix(test::DataPath("lidar_pair_fast_gicp/relative.txt"));
  IcpPointToPlaneConfig c;
  c.max_correspondence_distance_m = 1.0;
  c.final_correspondence_distance_m = 0.1;
  c.source_voxel_m = c.target_voxel_m = 0.1;
  c.min_range_m = 1.5;
  c.translation_eps_m = c.rotation_eps_rad = 1e-3;
  const RegistrationResult r = IcpPointToPlane(source, target, Pose::Identity(), c);
  const double et = (r.T_target_source.translation() - T_reference.translation()).norm();
  const double er = RotationErrorDeg(r.T_target_source, T_reference);
  RecordError("lidar_cli_preset", et, er);
  EXPECT_LT(et, 0.02);  // the bar, as above
  EXPECT_LT(er, 0.2);
}

TEST(IcpRealData, LidarPairWithDerivedDefaultsMatchesReference) {
  VOXFUSE_REQUIRE_DATA("lidar_pair_fast_gicp/relative.txt");
  const PointCloud target = io::ReadPointCloud(test::DataPath("lidar_pair_fast_gicp/251370668.pcd"));
  const PointCloud source = io::ReadPointCloud(test::DataPath("lidar_pair_fast_gicp/251371071.pcd"));
  const Pose T_reference = io::ReadPoseMatrix(test::DataPath("lidar_pair_fast_gicp/relative.txt"));
  const RegistrationResult r = IcpPointToPlane(source, target, Pose::Identity());
  const double et = (r.T_target_source.translation() - T_reference.translation()).norm();
  const double er = RotationErrorDeg(r.T_target_source, T_reference);
  RecordError("lidar_derived", et, er);
  EXPECT_LT(et, 0.02);  // the bar, as above
  EXPECT_LT(er, 0.2);
}

}  // namespace
}  // namespace voxfuse
