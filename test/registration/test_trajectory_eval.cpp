// ATE / RPE against constructed trajectories with known errors.
#include <voxfuse/core/error.hpp>
#include <voxfuse/registration/gauss_newton.hpp>
#include <voxfuse/registration/trajectory_eval.hpp>

#include <gtest/gtest.h>

#include <random>

namespace voxfuse {
namespace {

std::vector<Pose> Circle(int n) {
  std::vector<Pose> poses;
  for (int i = 0; i < n; ++i) {
    Pose T = Pose::Identity();
    const double a = 0.1 * i;
    T.linear() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(std::cos(a), std::sin(a), 0.05 * i);
    poses.push_back(T);
  }
  return poses;
}

TEST(EvaluateTrajectory, ARigidlyMovedCopyHasZeroError) {
  const auto gt = Circle(40);
  Vector6d d;
  d << 0.5, -2.0, 1.0, 0.3, -0.2, 1.1;
  const Pose offset = ExpSe3(d);
  std::vector<Pose> est;
  for (const auto& T : gt) est.push_back(offset * T);
  const TrajectoryErrors e = EvaluateTrajectory(est, gt);
  EXPECT_LT(e.ate_rmse_m, 1e-9);
  EXPECT_LT(e.rpe_trans_rmse_m, 1e-9);
  EXPECT_LT(e.rpe_rot_rmse_deg, 1e-6);
  EXPECT_TRUE(e.T_gt_est.isApprox(offset.inverse(), 1e-9));
  EXPECT_EQ(e.rpe_pairs, 39u);
}

TEST(EvaluateTrajectory, MeasuresAKnownPositionError) {
  // Alternating +-1 cm offsets along z on a planar circle: the best alignment leaves them (mean zero), ATE = 1 cm.
  const auto gt = Circle(40);
  std::vector<Pose> est = gt;
  for (size_t i = 0; i < est.size(); ++i) est[i].translation().z() += (i % 2 ? 0.01 : -0.01);
  const TrajectoryErrors e = EvaluateTrajectory(est, gt);
  EXPECT_NEAR(e.ate_rmse_m, 0.01, 1e-3);  // alignment can absorb a little of a 40-sample pattern
  // RPE over delta 1: consecutive offsets differ by 2 cm in z.
  EXPECT_NEAR(e.rpe_trans_rmse_m, 0.02, 1e-9);
}

TEST(EvaluateTrajectory, MeasuresAKnownRotationDrift) {
  auto gt = Circle(20);
  for (auto& T : gt) T.linear().setIdentity();  // translation-only truth: relative rotations are the drift alone
  std::vector<Pose> est = gt;
  for (size_t i = 0; i < est.size(); ++i)
    est[i].linear() = est[i].linear() * Eigen::AngleAxisd(0.01 * i, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const TrajectoryErrors e = EvaluateTrajectory(est, gt, 2);
  EXPECT_NEAR(e.rpe_rot_rmse_deg, 0.02 * 180.0 / M_PI, 1e-9);  // 0.01 rad per frame over delta 2
  EXPECT_LT(e.ate_rmse_m, 1e-9);                               // orientation only: positions untouched
}

TEST(EvaluateTrajectory, RejectsMismatchedInput) {
  EXPECT_THROW(EvaluateTrajectory(Circle(3), Circle(4)), Error);
  EXPECT_THROW(EvaluateTrajectory({}, {}), Error);
  EXPECT_THROW(EvaluateTrajectory(Circle(3), Circle(3), 0), Error);
}

TEST(AssociateTimestamps, PairsNearestWithinTolerance) {
  const auto pairs = AssociateTimestamps({0.0, 0.1, 0.2, 0.5}, {0.005, 0.099, 0.3, 0.51}, 0.02);
  ASSERT_EQ(pairs.size(), 3u);
  EXPECT_EQ(pairs[0], (std::pair<size_t, size_t>{0, 0}));
  EXPECT_EQ(pairs[1], (std::pair<size_t, size_t>{1, 1}));
  EXPECT_EQ(pairs[2], (std::pair<size_t, size_t>{3, 3}));
}

}  // namespace
}  // namespace voxfuse
