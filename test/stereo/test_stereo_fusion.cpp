// Stereo depth into the map: the inverse-variance weights, the held-out check on a real KITTI clip fused with its
// ground-truth poses (the bar), and stereo points in an elevation map with per-point height variances.
#include <voxfuse/core/raycast.hpp>
#include <voxfuse/fusion/elevation_integration.hpp>
#include <voxfuse/io/trajectory_io.hpp>
#include <voxfuse/stereo/stereo_fusion.hpp>

#include "stereo_test_util.hpp"

#include <algorithm>
#include <cmath>

namespace voxfuse::stereo {
namespace {

using test::ExpectErrorWith;

RectifiedStereo Rig() {
  RectifiedStereo s;
  s.camera = {64, 48, 700.0, 700.0, 32.0, 24.0};
  s.baseline = 0.5;
  return s;
}

// w = min(1, (sigma_ref / sigma_z)^2) with sigma_z = z^2 sigma_d / (f b): 1 up to z_ref, then (z_ref / z)^4.
TEST(StereoWeights, FollowInverseDepthVariance) {
  const RectifiedStereo rig = Rig();
  StereoWeightConfig config;  // sigma_d 0.5 px, reference 5 cm, min 1/64
  const double k = 0.5 / (700.0 * 0.5), z_ref = std::sqrt(0.05 / k);  // sigma_z(z_ref) = 5 cm: z_ref = 5.92 m
  DepthImage depth(64, 48, 0.f);
  depth(1, 0) = static_cast<float>(0.5 * z_ref);
  depth(2, 0) = static_cast<float>(z_ref);
  depth(3, 0) = static_cast<float>(2.0 * z_ref);
  depth(4, 0) = static_cast<float>(2.9 * z_ref);  // (1 / 2.9)^4 = 1 / 70.7 < 1 / 64: dropped
  const Image<float> w = StereoDepthWeights(depth, rig, config);
  EXPECT_EQ(w(0, 0), 0.f);
  EXPECT_FLOAT_EQ(w(1, 0), 1.f);
  EXPECT_NEAR(w(2, 0), 1.f, 1e-5);
  EXPECT_NEAR(w(3, 0), 1.0 / 16.0, 1e-5);
  EXPECT_EQ(w(4, 0), 0.f);
  config.reference_sigma_m = 0;
  ExpectErrorWith([&] { StereoDepthWeights(depth, rig, config); }, {"reference_sigma_m"});
  ExpectErrorWith([&] { StereoDepthWeights(DepthImage(10, 10, 1.f), rig); }, {"10x10", "64x48"});
}

// IntegrateDepth's pixel weights: two fronto-parallel walls at 1.00 m (weight 1) and 1.03 m (weight 3) fuse to
// their weighted mean, 1.0225 m (unweighted: 1.015 m); weight-0 pixels change nothing; bad weights are named.
// Tolerance 2 mm: the rendered crossing interpolates linearly between voxels of a planar TSDF (exact up to the
// 16-bit sdf step, truncation / 32767) and the raycast's refinement; the two hypotheses are 7.5 mm apart.
TEST(StereoWeights, IntegrateDepthAveragesByPixelWeight) {
  const PinholeCamera camera{64, 48, 50.0, 50.0, 31.5, 23.5};
  Volume volume({0.02, 0.08});
  DepthIntegrationConfig config;
  const DepthImage near_wall(64, 48, 1.00f), far_wall(64, 48, 1.03f);
  const Image<float> one(64, 48, 1.f), three(64, 48, 3.f), zero(64, 48, 0.f);
  IntegrateDepth(volume, near_wall, camera, Pose::Identity(), config, nullptr, &one);
  IntegrateDepth(volume, far_wall, camera, Pose::Identity(), config, nullptr, &three);
  const IntegrationStats none = IntegrateDepth(volume, DepthImage(64, 48, 0.9f), camera, Pose::Identity(), config,
                                               nullptr, &zero);
  EXPECT_EQ(none.voxel_updates, 0u);
  RaycastConfig rc;
  rc.max_depth_m = 2.0;
  const RaycastImage render = Raycast(volume, camera, Pose::Identity(), rc);
  EXPECT_NEAR(render.depth(32, 24), 1.0225, 0.002);
  EXPECT_NEAR(render.depth(10, 40), 1.0225, 0.002);
  Image<float> bad(64, 48, 1.f);
  bad(3, 3) = -1.f;
  ExpectErrorWith([&] { IntegrateDepth(volume, near_wall, camera, Pose::Identity(), config, nullptr, &bad); },
                  {"pixel weights", "-1"});
  const Image<float> small(10, 10, 1.f);
  ExpectErrorWith([&] { IntegrateDepth(volume, near_wall, camera, Pose::Identity(), config, nullptr, &small); },
                  {"pixel weight image", "10x10"});
}

struct KittiClip {
  std::vector<GreyImage> left, right;
  std::vector<Pose> poses;
  RectifiedStereo stereo;
};

KittiClip LoadClip(const std::string& name) {
  const auto dir = test::DataPath(name);
  KittiClip clip;
  clip.poses = io::ReadKittiTrajectory(dir / "poses.txt").poses;
  for (size_t i = 0; i < clip.poses.size(); ++i) {
    char file[16];
    std::snprintf(file, sizeof(file), "%06zu.png", i);
    clip.left.push_back(ReadGrey(dir / "left" / file));
    clip.right.push_back(ReadGrey(dir / "right" / file));
  }
  clip.stereo = ReadKittiStereo(dir / "calib.txt", clip.left[0].width, clip.left[0].height);
  return clip;
}

// The check: fuse every frame but each fourth (3, 7, 11, 15, 19) with the ground-truth poses, render
// the volume (core Raycast: the mesh's zero crossing) at each held-out frame and compare its disparity
// fb / z with that frame's own matched disparity (its fused pixels: matched, 1-40 m, weight above 1/64): median |error| at most 1 px. What makes the bar reachable:
// 10 cm voxels give a few cm of surface error, 0.1-0.3 px at the 5-20 m of most matched pixels; the GPS/INS
// poses add cm-level errors (SOURCE.md). Measured (kitti06): see bench/stereo/RESULTS.md.
TEST(KittiStereoFusion, HeldOutFramesAgreeWithTheMap) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti06");
  const KittiClip clip = LoadClip("stereo_vo_kitti06");
  DisparityConfig disparity;
  disparity.num_disparities = 128;
  StereoFusionConfig fusion;
  Volume volume({0.1, 0.4});
  DisparityWorkspace workspace;
  std::vector<StereoDepthFrame> held_out;
  std::vector<size_t> held_index;
  for (size_t i = 0; i < clip.poses.size(); ++i) {
    StereoDepthFrame frame =
        ComputeStereoDepth(clip.left[i], clip.right[i], clip.stereo, disparity, fusion, 0.1, workspace);
    if (i % 4 == 3) {
      held_out.push_back(std::move(frame));
      held_index.push_back(i);
      continue;
    }
    const IntegrationStats stats = FuseStereoDepth(volume, frame, clip.stereo, clip.poses[i], fusion);
    EXPECT_GT(stats.points, 100000u) << "frame " << i;
  }
  const double fb = clip.stereo.camera.fx * clip.stereo.baseline;
  RaycastConfig raycast;
  raycast.min_depth_m = fusion.min_depth_m;
  raycast.max_depth_m = fusion.max_depth_m;
  std::vector<float> all;
  for (size_t h = 0; h < held_out.size(); ++h) {
    const RaycastImage render = Raycast(volume, clip.stereo.camera, clip.poses[held_index[h]], raycast);
    std::vector<float> errors;
    size_t matched = 0;
    for (size_t p = 0; p < render.depth.data.size(); ++p) {
      const float z_frame = held_out[h].depth.data[p], z_map = render.depth.data[p];
      if (!(held_out[h].weights.data[p] > 0)) continue;  // matched and within the fused depths
      ++matched;
      if (!(z_map > 0)) continue;
      errors.push_back(std::abs(static_cast<float>(fb / z_map - fb / z_frame)));
    }
    // The map covers most of the frame; not all: a held-out frame sees past the last fused frame (19), and
    // pixels seen only by rays that end short of the band are unobserved (measured 55-78 %).
    ASSERT_GT(errors.size(), matched * 2 / 5) << "frame " << held_index[h] << ": the map covers too little of it";
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    const float median = errors[errors.size() / 2];
    std::cout << "held-out frame " << held_index[h] << ": median disparity error " << median << " px over "
              << errors.size() << " of " << matched << " matched pixels\n";
    EXPECT_LE(median, 1.0f) << "frame " << held_index[h];
    all.insert(all.end(), errors.begin(), errors.end());
  }
  std::nth_element(all.begin(), all.begin() + all.size() / 2, all.end());
  std::cout << "all held-out frames: median disparity error " << all[all.size() / 2] << " px\n";
}

// Stereo points of a KITTI frame in an elevation map (z up: world y is down in KITTI's camera frame). The road
// in front of the car lies 1.65 m below the camera (KITTI's mounting height; SOURCE.md measured 1.64-1.73 m) and
// the cells' posterior variance grows with distance, as sigma_z ~ z^2 says. The road is not level in the camera
// frame (pitch, slope), so its height is the camera's distance to a plane fitted to the road cells.
TEST(KittiStereoFusion, ElevationMapFromStereoPoints) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti06");
  const KittiClip clip = LoadClip("stereo_vo_kitti06");
  DisparityConfig disparity;
  disparity.num_disparities = 128;
  const DisparityResult d = ComputeDisparity(clip.left[0], clip.right[0], disparity);
  StereoPointsConfig points_config;
  points_config.max_depth_m = 30.0;
  points_config.stride = 2;
  const StereoPoints points = DisparityToPoints(d, clip.stereo, points_config);
  Pose T_map_camera = Pose::Identity();  // map x = camera x, map y = camera z, map z = -camera y
  T_map_camera.linear() << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  const Eigen::Vector3d up_camera = T_map_camera.linear().transpose() * Eigen::Vector3d::UnitZ();
  const std::vector<double> variances = HeightVariances(points, up_camera);
  ElevationMapConfig map_config;
  map_config.cell_size_m = 0.5;
  map_config.origin_world = Eigen::Vector3d::Zero();
  ElevationMap map(map_config);
  const CloudIntegrationStats stats = IntegrateCloud(map, points.ToCloud(), T_map_camera, 0.0, {}, &variances);
  EXPECT_GT(stats.points_fused, points.points.size() / 2);
  // Road cells 6-18 m ahead, 1.5 m either side: plane z = a x + b y + c by least squares.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  double near_var = 0, far_var = 0;
  size_t near_n = 0, far_n = 0;
  for (size_t q = 0; q < map.size(); ++q) {
    const Eigen::Vector2d c = map.CellCenterWorld(map.keys()[q]);
    const ElevationCell& cell = map.cells()[q];
    if (std::abs(c.x()) > 1.5 || c.y() < 6.0 || c.y() > 18.0 || cell.count < 3) continue;
    const Eigen::Vector3d row(c.x(), c.y(), 1.0);
    A += row * row.transpose();
    rhs += row * cell.mean_m;
    if (c.y() < 9.0) near_var += cell.variance_m2, ++near_n;
    if (c.y() > 14.0) far_var += cell.variance_m2, ++far_n;
  }
  ASSERT_GT(near_n, 5u);
  ASSERT_GT(far_n, 5u);
  const Eigen::Vector3d plane = A.ldlt().solve(rhs);
  const double height = std::abs(plane.z()) / std::sqrt(plane.x() * plane.x() + plane.y() * plane.y() + 1.0);
  near_var /= static_cast<double>(near_n);
  far_var /= static_cast<double>(far_n);
  std::cout << "camera " << height << " m above the road plane (slope " << plane.y() << "); cell variance "
            << near_var << " m^2 at 6-9 m, " << far_var << " m^2 at 14-18 m\n";
  EXPECT_NEAR(height, 1.65, 0.1);
  EXPECT_GT(far_var, 2.0 * near_var);
  std::vector<double> wrong(3, 1.0);
  ExpectErrorWith([&] { IntegrateCloud(map, points.ToCloud(), T_map_camera, 0.0, {}, &wrong); }, {"height variances"});
}

}  // namespace
}  // namespace voxfuse::stereo
