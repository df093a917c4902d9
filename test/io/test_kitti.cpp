#include <voxfuse/io/kitti.hpp>

#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>

#include "io_test_util.hpp"
#include "test_data.hpp"

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using test::ExpectErrorNaming;

std::string Records(const std::vector<std::array<float, 4>>& points) {
  std::string bytes;
  for (const auto& p : points) bytes.append(reinterpret_cast<const char*>(p.data()), 16);
  return bytes;
}

TEST(Kitti, ScanRecordsAndNaN) {
  const auto dir = test::ScratchDir("kitti_scan");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  test::WriteBytes(dir / "000000.bin", Records({{1.5f, -2.f, 0.25f, 0.9f}, {nan, 0, 0, 0}, {10.f, 20.f, 30.f, 0.f}}));
  const PointCloud scan = ReadPointCloud(dir / "000000.bin");  // dispatch by extension
  ASSERT_EQ(scan.size(), 2u);
  EXPECT_EQ(scan.points[0], Eigen::Vector3d(1.5, -2.0, 0.25));
  EXPECT_EQ(scan.points[1], Eigen::Vector3d(10, 20, 30));
  test::WriteBytes(dir / "bad.bin", Records({{1, 2, 3, 4}}) + "abc");
  ExpectErrorNaming([&] { ReadKittiScan(dir / "bad.bin"); }, dir / "bad.bin", "multiple of 16");
  ExpectErrorNaming([&] { ReadKittiScan(dir / "none.bin"); }, dir / "none.bin", "no such");
}

TEST(Kitti, LogWithCalibComposesCameraPoses) {
  const auto dir = test::ScratchDir("kitti_log");
  fs::create_directories(dir / "velodyne");
  for (const char* name : {"000001.bin", "000000.bin", "000002.bin"})
    test::WriteBytes(dir / "velodyne" / name, Records({{1, 2, 3, 0}}));
  // KITTI odometry calib.txt: P0..P3 lines and Tr (velodyne -> cam0), here a 90 degree axis swap plus offset.
  test::WriteBytes(dir / "calib.txt",
                   "P0: 7.18e+02 0 6.07e+02 0 0 7.18e+02 1.85e+02 0 0 0 1 0\n"
                   "Tr: 0 -1 0 -0.01 0 0 -1 -0.07 1 0 0 -0.27\n");
  Trajectory cam;
  for (int i = 0; i < 3; ++i) {
    Pose T = Pose::Identity();
    T.linear() = Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitY()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.1 * i, 0, 1.0 * i);
    cam.poses.push_back(T);
    cam.timestamps.push_back(i);
  }
  WriteKittiTrajectory(dir / "poses.txt", cam);
  const KittiLog log = ReadKittiLog(dir);
  ASSERT_EQ(log.scan_paths.size(), 3u);
  EXPECT_NE(log.scan_paths[0].find("000000.bin"), std::string::npos);  // sorted
  EXPECT_NE(log.scan_paths[2].find("000002.bin"), std::string::npos);
  ASSERT_TRUE(log.T_cam_velo);
  // A velodyne point straight ahead (x forward) is the camera's z forward after Tr.
  EXPECT_TRUE((*log.T_cam_velo * Eigen::Vector3d(1, 0, 0)).isApprox(Eigen::Vector3d(-0.01, -0.07, 0.73)));
  ASSERT_EQ(log.T_world_velo.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(log.T_world_velo[i].isApprox(cam.poses[i] * *log.T_cam_velo, 1e-14));

  // Pose count must match scan count; explicit poses file overrides.
  Trajectory two = cam;
  two.poses.pop_back();
  WriteKittiTrajectory(dir / "two.txt", two);
  ExpectErrorNaming([&] { ReadKittiLog(dir, dir / "two.txt"); }, dir / "two.txt", "2 poses for 3 scans");
  ExpectErrorNaming([&] { ReadKittiLog(dir / "missing"); }, dir / "missing", "no such folder");
}

TEST(Kitti, WrittenLogReadsBack) {
  const auto dir = test::ScratchDir("kitti_write") / "sim";
  std::vector<PointCloud> scans(2);
  scans[0].points = {{1, 2, 3}, {-4, 5.5, 6}};
  scans[1].points = {{7, 8, 9}};
  std::vector<Pose> poses(2, Pose::Identity());
  poses[1].translation() = Eigen::Vector3d(1, 0, 0);
  WriteKittiLog(dir, scans, poses);
  const KittiLog log = ReadKittiLog(dir);
  ASSERT_EQ(log.scan_paths.size(), 2u);
  EXPECT_FALSE(log.T_cam_velo);
  EXPECT_EQ(log.T_world_velo[1].matrix(), poses[1].matrix());
  EXPECT_EQ(ReadKittiScan(log.scan_paths[0]).points, scans[0].points);  // small integers and halves: exact in float
}

}  // namespace
}  // namespace voxfuse::io
