// Virtual sensors: depth camera against analytic planes (exact and noisy), lidar ranges in a closed room and
// over a ground plane, determinism, and viewpoint-grid geometry.
#include <voxfuse/sim/sensors.hpp>
#include <voxfuse/core/error.hpp>
#include <voxfuse/sim/shapes.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace voxfuse::sim {
namespace {

using Eigen::Vector3d;

Scene WallAt(double z) {  // the solid z >= z_wall, seen from the origin looking along +z
  Scene scene;
  scene.Add(std::make_shared<HalfSpace>(Vector3d(0, 0, -1), -z));
  return scene;
}

TEST(RenderDepth, ExactOnAFrontoParallelPlane) {
  DepthCameraConfig config;
  config.noise_sigma_at_1m_m = 0.0;
  const DepthImage depth = RenderDepth(WallAt(2.0), config, Pose::Identity());
  ASSERT_EQ(depth.width, 640);
  ASSERT_EQ(depth.height, 480);
  for (float d : depth.data) ASSERT_EQ(d, 2.0f);  // z = t / |ray| is exact to float rounding
}

TEST(RenderDepth, ExactOnATiltedPlaneFromARotatedCamera) {
  DepthCameraConfig config;
  config.noise_sigma_at_1m_m = 0.0;
  config.num_threads = 2;
  Pose T_world_camera = Pose::Identity();
  T_world_camera.linear() = Eigen::AngleAxisd(0.3, Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  T_world_camera.translation() = Vector3d(0.2, -0.1, 0.3);
  const Vector3d n_world = Vector3d(0.2, -0.1, -1.0).normalized();
  const double offset = n_world.dot(Vector3d(0, 0, 2.5));  // plane through (0, 0, 2.5)
  Scene scene;
  scene.Add(std::make_shared<HalfSpace>(n_world, offset));
  const DepthImage depth = RenderDepth(scene, config, T_world_camera);
  // Plane in the camera frame: n_c . p = d_c; the pixel ray r (z = 1) meets it at depth d_c / (n_c . r).
  const Vector3d n_c = T_world_camera.linear().transpose() * n_world;
  const double d_c = offset - n_world.dot(T_world_camera.translation());
  int checked = 0;
  for (int v = 0; v < 480; v += 7) {
    for (int u = 0; u < 640; u += 7) {
      const double z = d_c / n_c.dot(config.camera.RayDirection(u, v));
      if (z < config.min_range_m || z > config.max_range_m) {
        EXPECT_EQ(depth(u, v), 0.0f);
        continue;
      }
      EXPECT_NEAR(depth(u, v), z, 1e-6 * z);  // float storage: relative 6e-8
      ++checked;
    }
  }
  EXPECT_GT(checked, 5000);
}

TEST(RenderDepth, RangeLimitsInvalidate) {
  DepthCameraConfig config;
  config.noise_sigma_at_1m_m = 0.0;
  for (float d : RenderDepth(WallAt(0.2), config, Pose::Identity()).data) ASSERT_EQ(d, 0.0f);  // < min range
  for (float d : RenderDepth(WallAt(6.0), config, Pose::Identity()).data) ASSERT_EQ(d, 0.0f);  // > max range
  EXPECT_THROW(RenderDepth(WallAt(2.0), DepthCameraConfig{{}, 1.0, 0.5}, Pose::Identity()), Error);
}

TEST(RenderDepth, NoiseFollowsTheQuadraticModel) {
  DepthCameraConfig config;
  config.seed = 11;
  const double z = 2.0, sigma = config.noise_sigma_at_1m_m * z * z;
  const DepthImage depth = RenderDepth(WallAt(z), config, Pose::Identity(), 3);
  double sum = 0.0, sum2 = 0.0;
  for (float d : depth.data) {
    sum += d - z;
    sum2 += (d - z) * (d - z);
  }
  const double n = static_cast<double>(depth.data.size());
  const double mean = sum / n, std_dev = std::sqrt(sum2 / n - mean * mean);
  // N = 307200 samples: the sample std has relative standard error 1/sqrt(2N) = 0.13 %, so 10 % is > 70
  // standard errors; the mean's standard error is sigma/sqrt(N) = 1.1e-5 m, 5 of them = 5.4e-5.
  EXPECT_NEAR(std_dev, sigma, 0.1 * sigma);
  EXPECT_NEAR(mean, 0.0, 5.0 * sigma / std::sqrt(n));
}

TEST(RenderDepth, DeterministicAndIndependentOfThreadCount) {
  DepthCameraConfig config;
  config.camera.width = 160;
  config.camera.height = 120;
  config.camera.cx = 79.5;
  config.camera.cy = 59.5;
  config.camera.fx = config.camera.fy = 131.25;
  const Scene scene = MakeEngineScene(4);
  const Pose T = EngineViewpoints()[4];
  config.num_threads = 1;
  const DepthImage one = RenderDepth(scene, config, T, 5);
  config.num_threads = 2;
  const DepthImage two = RenderDepth(scene, config, T, 5);
  EXPECT_EQ(one.data, two.data);
  const DepthImage other_frame = RenderDepth(scene, config, T, 6);
  EXPECT_NE(one.data, other_frame.data);
  int valid = 0;
  for (float d : one.data) valid += d > 0.0f;
  EXPECT_GT(valid, 160 * 120 / 2);
}

TEST(ScanLidar, RangesInAClosedRoomAreExact) {
  Scene room;
  const InsideOutBox walls(Pose(Eigen::Translation3d(0, 0, 1.25)), {2.0, 1.5, 1.25});
  room.Add(std::make_shared<InsideOutBox>(walls));
  LidarConfig config;
  config.beams = 16;
  config.azimuth_steps = 360;
  config.noise_sigma_m = 0.0;
  Pose T_world_sensor = Pose::Identity();
  T_world_sensor.linear() = Eigen::AngleAxisd(0.5, Vector3d::UnitZ()).toRotationMatrix();
  T_world_sensor.translation() = Vector3d(0.3, -0.2, 1.2);
  const PointCloud cloud = ScanLidar(room, config, T_world_sensor);
  ASSERT_EQ(cloud.size(), 16u * 360u);  // closed room: every ray returns, in beam-major order
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Vector3d& p = cloud.points[i];
    EXPECT_LT(std::abs(walls.SignedDistance(T_world_sensor * p)), 1e-9);
    const int beam = static_cast<int>(i / 360), step = static_cast<int>(i % 360);
    const double el =
        (config.min_elevation_deg + (config.max_elevation_deg - config.min_elevation_deg) * beam / 15) * M_PI / 180.0;
    const double az = 2.0 * M_PI * step / 360;
    const Vector3d dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    EXPECT_NEAR(p.normalized().dot(dir), 1.0, 1e-12);
  }
  // With noise: range errors are N(0, sigma); 5760 samples give the std to 0.9 % (1 standard error).
  config.noise_sigma_m = 0.02;
  const PointCloud noisy = ScanLidar(room, config, T_world_sensor, 2);
  ASSERT_EQ(noisy.size(), cloud.size());
  double sum2 = 0.0;
  for (size_t i = 0; i < noisy.size(); ++i) {
    const double e = noisy.points[i].norm() - cloud.points[i].norm();
    sum2 += e * e;
  }
  EXPECT_NEAR(std::sqrt(sum2 / noisy.size()), 0.02, 0.1 * 0.02);
  config.num_threads = 1;
  EXPECT_EQ(ScanLidar(room, config, T_world_sensor, 2).points, noisy.points);
}

TEST(ScanLidar, MissesAreDroppedOverAGroundPlane) {
  Scene ground;
  ground.Add(std::make_shared<HalfSpace>(Vector3d::UnitZ(), 0.0));
  LidarConfig config;
  config.beams = 8;
  config.azimuth_steps = 100;
  config.min_elevation_deg = -30.0;
  config.max_elevation_deg = 5.0;  // elevations -30, -25, ..., 5: six beams look down, two do not
  config.noise_sigma_m = 0.0;
  Pose T_world_sensor(Eigen::Translation3d(1.0, 2.0, 1.8));
  const PointCloud cloud = ScanLidar(ground, config, T_world_sensor);
  ASSERT_EQ(cloud.size(), 6u * 100u);
  for (const Vector3d& p : cloud.points) {
    EXPECT_NEAR(p.z(), -1.8, 1e-12);
    const double range = p.norm(), el = std::asin(p.z() / range);
    EXPECT_NEAR(range, 1.8 / std::sin(-el), 1e-9);
  }
}

TEST(ViewpointGrid, CamerasLieOnThePlaneAndLookAlongItsNormal) {
  Pose T_world_plane = Pose::Identity();
  T_world_plane.linear() = Eigen::AngleAxisd(0.8, Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  T_world_plane.translation() = Vector3d(1, 2, 3);
  const std::vector<Pose> poses = ViewpointGrid(T_world_plane, 2, 3, 0.1);
  ASSERT_EQ(poses.size(), 6u);
  Vector3d mean = Vector3d::Zero();
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_TRUE(poses[i].linear().isApprox(T_world_plane.linear(), 1e-12));  // camera axes = plane axes
    const Vector3d p_plane = T_world_plane.inverse() * poses[i].translation();
    EXPECT_NEAR(p_plane.z(), 0.0, 1e-12);
    EXPECT_NEAR(p_plane.x(), (static_cast<int>(i % 3) - 1) * 0.1, 1e-12);    // columns along plane x
    EXPECT_NEAR(p_plane.y(), (static_cast<int>(i / 3) - 0.5) * 0.1, 1e-12);  // rows along plane y
    mean += poses[i].translation() / 6.0;
  }
  EXPECT_LT((mean - T_world_plane.translation()).norm(), 1e-12);  // centred on the plane origin
  EXPECT_THROW(ViewpointGrid(T_world_plane, 0, 3, 0.1), Error);
}

}  // namespace
}  // namespace voxfuse::sim
