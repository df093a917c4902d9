#include <voxfuse/io/depth_log.hpp>

#include <voxfuse/io/image_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>

#include "io_test_util.hpp"
#include "test_data.hpp"

#include <cmath>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using test::ExpectErrorNaming;

TEST(DepthLog, SevenScenesRealLog) {
  VOXFUSE_REQUIRE_DATA("sevenscenes_tsdf_fusion/frames");
  const auto dir = test::DataPath("sevenscenes_tsdf_fusion");
  const DepthLog log = ReadDepthLog(dir);
  EXPECT_EQ(log.layout, "7scenes");
  ASSERT_EQ(log.frames.size(), 150u);  // SOURCE.md: frames 000000-000149
  EXPECT_EQ(log.camera.width, 640);
  EXPECT_EQ(log.camera.height, 480);
  EXPECT_EQ(log.camera.fx, 585.0);
  EXPECT_EQ(log.camera.cx, 320.0);
  EXPECT_EQ(log.camera.cy, 240.0);
  EXPECT_EQ(log.depth_scale, 1000.0);
  EXPECT_NE(log.frames[149].depth_path.find("frame-000149.depth.png"), std::string::npos);
  EXPECT_NEAR(log.frames[30].timestamp, 1.0, 1e-12);  // 30 Hz
  ASSERT_TRUE(log.frames[0].T_world_camera);
  // First row of frame-000000.pose.txt. Its rotation is orthonormal only to ~1e-4 (KinectFusion output); the
  // reader projects it onto SO(3), which moves entries by up to ~5e-5.
  EXPECT_NEAR(log.frames[0].T_world_camera->matrix()(0, 0), 0.9093129, 1e-4);
  EXPECT_NEAR(log.frames[0].T_world_camera->matrix()(0, 1), 0.27262229, 1e-4);
  EXPECT_NEAR(log.frames[0].T_world_camera->translation().x(), -0.34045634, 1e-12);
  const DepthImage depth = LoadDepthFrame(log, 0);
  EXPECT_EQ(depth.width, 640);
  ExpectErrorNaming([&] { LoadDepthFrame(log, 150); }, "depth log", "out of range");
}

TEST(DepthLog, WrittenLogReadsBack) {
  const auto dir = test::ScratchDir("depthlog_write") / "sim";
  PinholeCamera camera;
  camera.width = 32;
  camera.height = 24;
  camera.fx = camera.fy = 30.5;
  camera.cx = 15.5;
  camera.cy = 11.5;
  std::vector<std::pair<DepthImage, Pose>> frames;
  for (int i = 0; i < 3; ++i) {
    DepthImage depth(32, 24, 0.0f);
    for (int v = 0; v < 24; ++v)
      for (int u = 0; u < 32; ++u) depth(u, v) = (u + v) % 5 == 0 ? 0.0f : 0.5f + 0.01f * u + 0.1f * i;
    Pose pose = Pose::Identity();
    pose.linear() = Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    pose.translation() = Eigen::Vector3d(i, -0.5 * i, 2.0);
    frames.emplace_back(depth, pose);
  }
  WriteSevenScenesLog(dir, camera, 1000.0, frames);
  const DepthLog log = ReadDepthLog(dir);
  ASSERT_EQ(log.frames.size(), 3u);
  EXPECT_EQ(log.camera.width, 32);
  EXPECT_EQ(log.camera.fx, 30.5);
  EXPECT_EQ(log.camera.cy, 11.5);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(log.frames[i].T_world_camera);
    EXPECT_EQ(log.frames[i].T_world_camera->matrix(), frames[i].second.matrix());  // 17 digits: exact
    const DepthImage back = LoadDepthFrame(log, i);
    for (size_t p = 0; p < back.data.size(); ++p)
      ASSERT_NEAR(back.data[p], frames[i].first.data[p], 0.5e-3 + 1e-6);  // quantised to 1 mm
  }
  // Wrong-size frame is refused before anything is written for it.
  frames[1].first = DepthImage(8, 8, 1.0f);
  ExpectErrorNaming([&] { WriteSevenScenesLog(dir, camera, 1000.0, frames); }, "frame-000001.depth.png", "camera");
}

TEST(DepthLog, TumAssociationWithinTwentyMilliseconds) {
  const auto dir = test::ScratchDir("depthlog_tum");
  fs::create_directories(dir / "depth");
  const double stamps[] = {100.000, 100.033, 100.066, 100.500};
  std::string list = "# depth maps\n# file: 'rgbd_dataset_freiburg1_xyz.bag'\n# timestamp filename\n";
  for (int i = 0; i < 4; ++i) {
    const std::string name = "depth/" + std::to_string(i) + ".png";
    WriteDepthPng16(dir / name, DepthImage(8, 6, 1.0f), 5000.0);
    list += std::to_string(stamps[i]) + " " + name + "\n";
  }
  test::WriteBytes(dir / "depth.txt", list);
  // Ground truth at 100 Hz-ish, offset by 4 ms; no pose near 100.5 (gap > 20 ms).
  Trajectory truth;
  for (int k = 0; k < 10; ++k) {
    Pose pose = Pose::Identity();
    pose.translation() = Eigen::Vector3d(k, 0, 0);
    truth.timestamps.push_back(99.984 + 0.01 * k);
    truth.poses.push_back(pose);
  }
  WriteTumTrajectory(dir / "groundtruth.txt", truth);
  const DepthLog log = ReadDepthLog(dir);
  EXPECT_EQ(log.layout, "tum");
  EXPECT_EQ(log.depth_scale, 5000.0);
  EXPECT_EQ(log.camera.fx, 517.3);  // fr1 default without camera.txt
  EXPECT_EQ(log.camera.width, 8);
  ASSERT_EQ(log.frames.size(), 4u);
  // 100.000 -> nearest 99.994 (k=1); 100.033 -> 100.034 (k=5); 100.066 -> 100.064 (k=8); 100.5 -> none.
  ASSERT_TRUE(log.frames[0].T_world_camera && log.frames[1].T_world_camera && log.frames[2].T_world_camera);
  EXPECT_EQ(log.frames[0].T_world_camera->translation().x(), 2.0);
  EXPECT_EQ(log.frames[1].T_world_camera->translation().x(), 5.0);
  EXPECT_EQ(log.frames[2].T_world_camera->translation().x(), 8.0);
  EXPECT_FALSE(log.frames[3].T_world_camera);
  EXPECT_FLOAT_EQ(LoadDepthFrame(log, 3)(0, 0), 1.0f);

  test::WriteBytes(dir / "camera.txt", "# fx fy cx cy\n600 601 320 240\n");
  EXPECT_EQ(ReadTumLog(dir).camera.fy, 601.0);
}

TEST(DepthLog, ErrorsNameFolderOrFile) {
  const auto dir = test::ScratchDir("depthlog_errors");
  ExpectErrorNaming([&] { ReadDepthLog(dir / "none"); }, dir / "none", "no such folder");
  ExpectErrorNaming([&] { ReadDepthLog(dir); }, dir, "no frame-NNNNNN.depth.png");
  WriteDepthPng16(dir / "frame-000000.depth.png", DepthImage(4, 4, 1.0f), 1000.0);
  test::WriteBytes(dir / "frame-000000.pose.txt", "1 0 0\n");
  ExpectErrorNaming([&] { ReadDepthLog(dir); }, dir / "frame-000000.pose.txt", "16 numbers");
  test::WriteBytes(dir / "frame-000000.pose.txt", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
  test::WriteBytes(dir / "camera-intrinsics.txt", "585 0 320\n0 585 240\n");
  ExpectErrorNaming([&] { ReadDepthLog(dir); }, dir / "camera-intrinsics.txt", "9 numbers");
  const auto tum = test::ScratchDir("depthlog_tum_bad");
  test::WriteBytes(tum / "depth.txt", "1.0\n");
  ExpectErrorNaming([&] { ReadDepthLog(tum); }, tum / "depth.txt", "line 1");
}

}  // namespace
}  // namespace voxfuse::io
