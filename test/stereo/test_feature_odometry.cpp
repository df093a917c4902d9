// FeatureOdometry (ReconstructionFromStereo / EstimationFromStereo) on synthetic pairs: a textured wall tracked,
// a blank frame lost (predicted pose kept, nothing fused, the next frame matched to the last tracked one), and
// settings and image sizes refused by name.
#include <voxfuse/stereo/feature_odometry.hpp>

#include "stereo_test_util.hpp"

namespace voxfuse::stereo {
namespace {

using test::ExpectErrorWith;

constexpr int kWidth = 320, kHeight = 160;
// A fronto-parallel wall at fx b / d = 3.75 m: near enough for stereo weights of 1 with 10 cm voxels (sigma_z =
// z^2 0.5 px / (f b) = 4.7 cm), so the tracked frame is fused.
constexpr double kDisparity = 40.0;

RectifiedStereo Rig() {
  RectifiedStereo s;
  s.camera = {kWidth, kHeight, 300.0, 300.0, 159.5, 79.5};
  s.baseline = 0.5;
  return s;
}

// Left = a band-limited random texture (3x3 box twice, so it has corners at every scale ORB uses), right = the
// same shifted by the disparity: x_right = x_left - d.
std::pair<GreyImage, GreyImage> Wall() {
  const Image<float> t = test::SmoothTexture(kWidth + 64, kHeight, 3);
  Image<float> left(kWidth, kHeight), right(kWidth, kHeight);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      left(x, y) = t(x + 16, y);
      right(x, y) = test::Sample(t, x + 16 + kDisparity, y);
    }
  return {test::ToGrey(left), test::ToGrey(right)};
}

FeatureOdometryConfig SmallConfig() {
  FeatureOdometryConfig c;
  c.grid_cols = 8, c.grid_rows = 4;
  c.disparity.num_disparities = 64;
  c.fusion.max_depth_m = 40.0;
  return c;
}

void LostFrameKeepsThePrediction(FeatureOdometryConfig config) {
  FeatureOdometry odometry(Rig(), config);
  const auto [left, right] = Wall();
  const FeatureOdometryFrame f0 = odometry.AddFrame(left, right);
  EXPECT_TRUE(f0.tracked);
  EXPECT_GT(f0.features, 100u);
  EXPECT_GT(f0.stereo_matches, 50u);
  EXPECT_GT(f0.mean_response, 0.0);
  EXPECT_GT(f0.integration.points, 0u);
  const GreyImage blank(kWidth, kHeight, 128);
  const FeatureOdometryFrame f1 = odometry.AddFrame(blank, blank);
  EXPECT_FALSE(f1.tracked);
  EXPECT_EQ(f1.features, 0u);
  EXPECT_EQ(f1.integration.points, 0u);  // lost frames are not fused
  EXPECT_TRUE(f1.T_world_camera.isApprox(Pose::Identity(), 1e-12));  // no motion yet: the prediction is identity
  // The same view again: matched to frame 0 (the last tracked one), exact correspondences, the identity motion.
  const FeatureOdometryFrame f2 = odometry.AddFrame(left, right);
  EXPECT_TRUE(f2.tracked);
  EXPECT_GT(f2.pnp_inliers, 50u);
  EXPECT_GT(f2.pnp_inlier_percent, 90.0);
  EXPECT_GT(f2.fundamental_inliers, 50u);
  EXPECT_EQ(f2.match_distance_ratio, 0.0);  // identical descriptors: every accepted distance is 0
  // Identical images give identical keypoints: each previous 3D point reprojects onto its own pixel at the
  // identity, whatever its depth error, so the identity is recovered to the solver's precision.
  EXPECT_LT(f2.reprojection_rmse_px, 1e-3);
  EXPECT_LT(f2.T_world_camera.translation().norm(), 1e-4);
  EXPECT_LT(Eigen::AngleAxisd(f2.T_world_camera.rotation()).angle(), 1e-5);
}

TEST(FeatureOdometry, LostFrameKeepsThePrediction) { LostFrameKeepsThePrediction(SmallConfig()); }

TEST(FeatureOdometry, WindowedLostFrameKeepsThePrediction) {
  FeatureOdometryConfig c = SmallConfig();
  c.window_size = 4;
  LostFrameKeepsThePrediction(c);
}

TEST(FeatureOdometry, RefusesBadSettingsAndSizes) {
  FeatureOdometryConfig c;
  c.grid_cols = 0;
  ExpectErrorWith([&] { FeatureOdometry(Rig(), c); }, {"grid_cols"});
  c = {};
  c.ratio = 1.5;
  ExpectErrorWith([&] { FeatureOdometry(Rig(), c); }, {"ratio"});
  c = {};
  c.min_inliers = 3;
  ExpectErrorWith([&] { FeatureOdometry(Rig(), c); }, {"min_inliers"});
  RectifiedStereo bad = Rig();
  bad.baseline = 0;
  ExpectErrorWith([&] { FeatureOdometry(bad, {}); }, {"baseline"});
  FeatureOdometry odometry(Rig(), SmallConfig());
  const GreyImage small(10, 10, 0);
  ExpectErrorWith([&] { odometry.AddFrame(small, small); }, {"10x10", "320x160"});
}

}  // namespace
}  // namespace voxfuse::stereo
