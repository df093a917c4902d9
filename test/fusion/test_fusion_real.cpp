// Real data: 150 7-Scenes frames fused at 2 cm and re-rendered at the given poses must agree with the input
// depth; the fast_gicp lidar pair fused with its reference relative pose must form one consistent map.
#include <voxfuse/core/raycast.hpp>
#include <voxfuse/fusion/integrate.hpp>
#include <voxfuse/io/depth_log.hpp>
#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>

#include <gtest/gtest.h>
#include <test_data.hpp>

#include <algorithm>
#include <cmath>

namespace voxfuse {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST(FusionReal, SevenScenesRerenderMatchesInputDepth) {
  VOXFUSE_REQUIRE_DATA("sevenscenes_tsdf_fusion");
  const io::DepthLog log = io::ReadDepthLog(test::DataPath("sevenscenes_tsdf_fusion"));
  ASSERT_EQ(log.frames.size(), 150u);
  const double voxel = 0.02;
  Volume volume({voxel, 3 * voxel});
  DepthIntegrationConfig config;
  config.max_depth_m = 5.0;
  std::vector<DepthImage> depth(log.frames.size());
  for (size_t i = 0; i < log.frames.size(); ++i) {
    depth[i] = io::LoadDepthFrame(log, i);
    ASSERT_TRUE(log.frames[i].T_world_camera.has_value());
    IntegrateDepth(volume, depth[i], log.camera, *log.frames[i].T_world_camera, config);
  }
  RaycastConfig ray;
  ray.max_depth_m = 6.0;
  size_t valid_in = 0, hit = 0;
  std::vector<double> errors;
  for (size_t i = 0; i < log.frames.size(); i += 15) {
    const RaycastImage render = Raycast(volume, log.camera, *log.frames[i].T_world_camera, ray);
    for (size_t p = 0; p < depth[i].data.size(); ++p) {
      const float d = depth[i].data[p];
      if (!(d > 0.0f && d <= config.max_depth_m)) continue;
      ++valid_in;
      if (render.depth.data[p] <= 0.0f) continue;
      ++hit;
      errors.push_back(std::abs(render.depth.data[p] - d));
    }
  }
  const double median = Median(errors);
  RecordProperty("active_voxels", static_cast<int>(volume.ActiveVoxelCount()));
  RecordProperty("bytes_per_voxel",
                 std::to_string(static_cast<double>(volume.MemoryBytes()) / volume.ActiveVoxelCount()));
  RecordProperty("rendered_fraction", std::to_string(static_cast<double>(hit) / valid_in));
  RecordProperty("median_abs_error_mm", std::to_string(1000.0 * median));
  EXPECT_LE(median, voxel);           // issue's bar: median |rendered - input depth| <= one voxel
  EXPECT_GE(hit, valid_in * 9 / 10);  // and the map explains (nearly) every valid input pixel
}

// Median |SDF| of map_cloud points (world frame) sampled in the volume, over observed samples.
double MedianAbsSdf(const Volume& volume, const PointCloud& cloud_world, size_t* observed) {
  SdfSampler sampler(volume);
  std::vector<double> v;
  for (const auto& p : cloud_world.points)
    if (const auto s = sampler.Sample(p)) v.push_back(std::abs(s->sdf_m));
  *observed = v.size();
  return Median(v);
}

TEST(FusionReal, LidarPairFusesIntoOneConsistentMap) {
  VOXFUSE_REQUIRE_DATA("lidar_pair_fast_gicp");
  const auto dir = test::DataPath("lidar_pair_fast_gicp");
  const PointCloud target = io::ReadPointCloud(dir / "251370668.pcd");
  const PointCloud source = io::ReadPointCloud(dir / "251371071.pcd");
  const Pose T_target_source = io::ReadPoseMatrix(dir / "relative.txt");
  const double voxel = 0.1;
  Volume map({voxel, 0.3});  // the lidar setting
  IntegrateScan(map, target, Pose::Identity());
  size_t observed_ok = 0, observed_bad = 0;
  const double ok = MedianAbsSdf(map, Transformed(source, T_target_source), &observed_ok);
  Pose wrong = T_target_source;
  wrong.translation() += Eigen::Vector3d(0.3, 0.0, 0.0);  // 30 cm off along the direction of travel
  wrong.linear() = Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()) * wrong.linear();
  const double bad = MedianAbsSdf(map, Transformed(source, wrong), &observed_bad);
  // Fusing the source with the reference pose keeps the map sharp: its points sit on the fused surface.
  IntegrateScan(map, source, T_target_source);
  size_t observed_fused = 0;
  const double fused = MedianAbsSdf(map, Transformed(source, T_target_source), &observed_fused);
  RecordProperty("median_abs_sdf_true_pose_mm", std::to_string(1000 * ok));
  RecordProperty("median_abs_sdf_wrong_pose_mm", std::to_string(1000 * bad));
  RecordProperty("median_abs_sdf_fused_mm", std::to_string(1000 * fused));
  EXPECT_GT(observed_ok, source.size() / 3);  // most of the source overlaps the target's observed space
  EXPECT_LE(ok, 0.5 * voxel);                 // consistent: within half a voxel of the target's surface
  EXPECT_GE(bad, 2.0 * ok);                   // and the check discriminates a 30 cm / 2 degree error
  EXPECT_LE(fused, 0.5 * voxel);
}

}  // namespace
}  // namespace voxfuse
