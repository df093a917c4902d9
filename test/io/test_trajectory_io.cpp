#include <voxfuse/io/trajectory_io.hpp>

#include "io_test_util.hpp"
#include "test_data.hpp"

#include <cmath>
#include <random>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using test::ExpectErrorNaming;

Trajectory RandomTrajectory(int n) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  Trajectory t;
  for (int i = 0; i < n; ++i) {
    Pose pose = Pose::Identity();
    pose.linear() = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
    pose.translation() = Eigen::Vector3d(g(rng), g(rng), g(rng)) * 100.0;
    t.timestamps.push_back(1305031102.175304 + 0.0333 * i);
    t.poses.push_back(pose);
  }
  return t;
}

TEST(TrajectoryIo, RealPoseMatrix) {
  VOXFUSE_REQUIRE_DATA("lidar_pair_fast_gicp/relative.txt");
  const Pose T = ReadPoseMatrix(test::DataPath("lidar_pair_fast_gicp/relative.txt"));
  // SOURCE.md: translation ~0.49 m forward, yaw ~0.6 deg; file values to 1e-6 (6 printed digits).
  EXPECT_NEAR(T.translation().x(), 0.485657, 1e-9);
  EXPECT_NEAR(T.translation().z(), -0.0131581, 1e-9);
  EXPECT_NEAR(T.linear()(0, 1), 0.0108432, 1e-5);  // re-orthonormalisation moves entries by < 1e-5
  EXPECT_NEAR(std::atan2(T.linear()(1, 0), T.linear()(0, 0)) * 180.0 / M_PI, -0.62, 0.01);  // yaw -0.0108 rad
  EXPECT_LT((T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(TrajectoryIo, PoseMatrixRoundTripIsExact) {
  const auto file = test::ScratchDir("posemat") / "T.txt";
  const Pose pose = RandomTrajectory(1).poses[0];
  WritePoseMatrix(file, pose);
  EXPECT_EQ(ReadPoseMatrix(file).matrix(), pose.matrix());
}

TEST(TrajectoryIo, KittiRoundTripIsExact) {
  const auto file = test::ScratchDir("kitti_traj") / "poses.txt";
  const Trajectory t = RandomTrajectory(50);
  WriteKittiTrajectory(file, t);
  const Trajectory back = ReadKittiTrajectory(file);
  ASSERT_EQ(back.size(), 50u);
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_EQ(back.poses[i].matrix(), t.poses[i].matrix());
    EXPECT_EQ(back.timestamps[i], static_cast<double>(i));
  }
}

TEST(TrajectoryIo, TumRoundTrip) {
  const auto file = test::ScratchDir("tum_traj") / "gt.txt";
  const Trajectory t = RandomTrajectory(50);
  WriteTumTrajectory(file, t);
  const Trajectory back = ReadTumTrajectory(file);
  ASSERT_EQ(back.size(), 50u);
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_EQ(back.timestamps[i], t.timestamps[i]);
    EXPECT_EQ(back.poses[i].translation(), t.poses[i].translation());
    // Quaternion -> matrix rounding: a few ulp.
    EXPECT_LT((back.poses[i].linear() - t.poses[i].linear()).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(TrajectoryIo, TumCommentsAndUnnormalisedQuaternion) {
  const auto file = test::ScratchDir("tum_comments") / "gt.txt";
  test::WriteBytes(file, "# ground truth\r\n\r\n1.5 1 2 3 0 0 0 2\r\n2.5 0 0 0 0 0 1 1\r\n");
  const Trajectory t = ReadTumTrajectory(file);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t.timestamps[1], 2.5);
  EXPECT_TRUE(t.poses[0].linear().isIdentity(1e-15));
  EXPECT_EQ(t.poses[0].translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_NEAR(Eigen::AngleAxisd(t.poses[1].linear()).angle(), M_PI / 2, 1e-12);  // q = (0,0,1,1)/sqrt2
}

TEST(TrajectoryIo, MalformedFilesNameFileAndLine) {
  const auto dir = test::ScratchDir("traj_bad");
  ExpectErrorNaming([&] { ReadTumTrajectory(dir / "none.txt"); }, dir / "none.txt", "no such");
  test::WriteBytes(dir / "short.txt", "1 2 3 4 5 6 7 8\n1 2 3\n");
  ExpectErrorNaming([&] { ReadTumTrajectory(dir / "short.txt"); }, dir / "short.txt", "line 2");
  test::WriteBytes(dir / "junk.txt", "1 2 3 4 5 6 7 x\n");
  ExpectErrorNaming([&] { ReadTumTrajectory(dir / "junk.txt"); }, dir / "junk.txt", "'x'");
  test::WriteBytes(dir / "scaled.txt", "2 0 0 0 0 1 0 0 0 0 1 0\n");
  ExpectErrorNaming([&] { ReadKittiTrajectory(dir / "scaled.txt"); }, dir / "scaled.txt", "not a rotation");
  test::WriteBytes(dir / "mirror.txt", "-1 0 0 0 0 1 0 0 0 0 1 0\n");
  ExpectErrorNaming([&] { ReadKittiTrajectory(dir / "mirror.txt"); }, dir / "mirror.txt", "not a rotation");
  test::WriteBytes(dir / "m15.txt", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0\n");
  ExpectErrorNaming([&] { ReadPoseMatrix(dir / "m15.txt"); }, dir / "m15.txt", "16 numbers");
  test::WriteBytes(dir / "lastrow.txt", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 1 1\n");
  ExpectErrorNaming([&] { ReadPoseMatrix(dir / "lastrow.txt"); }, dir / "lastrow.txt", "last row");
}

}  // namespace
}  // namespace voxfuse::io
