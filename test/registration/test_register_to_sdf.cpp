// Point-to-SDF registration against the exact SDF of the simulator room: convergence basin and determinism.
#include "analytic_volume.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/registration/gauss_newton.hpp>
#include <voxfuse/registration/register_to_sdf.hpp>
#include <voxfuse/registration/tracking.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <random>

namespace voxfuse {
namespace {

double RotationErrorDeg(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd((a.inverse() * b).rotation()).angle() * 180.0 / M_PI;
}

/// Pose perturbed by exactly `trans_m` along and `rot_deg` about random directions (applied in the world frame).
Pose Perturb(const Pose& T, double trans_m, double rot_deg, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d t = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized() * trans_m;
  const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  Pose D = Pose::Identity();
  D.linear() = Eigen::AngleAxisd(rot_deg * M_PI / 180.0, axis).toRotationMatrix();
  // Rotate about the camera centre so the rotation does not add translation of the camera itself.
  Pose out = T;
  out.linear() = D.linear() * T.linear();
  out.translation() = T.translation() + t;
  return out;
}

class RoomSdf : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new sim::Scene(sim::MakeRoomScene(7));
    VolumeConfig vc;
    vc.voxel_size_m = 0.02;
    vc.truncation_m = 0.10;
    volume_ = new Volume(test::AnalyticSdfVolume(*scene_, vc, scene_->Bounds()));
  }
  static void TearDownTestSuite() {
    delete volume_;
    delete scene_;
  }
  static std::vector<Eigen::Vector3d> Frame(const Pose& T_world_camera, int stride) {
    sim::DepthCameraConfig cc;
    cc.noise_sigma_at_1m_m = 0.0015;
    const DepthImage depth = sim::RenderDepth(*scene_, cc, T_world_camera, 1);
    return BackProjectDepth(depth, cc.camera, stride, 0.3, 5.0);
  }
  static sim::Scene* scene_;
  static Volume* volume_;
};
sim::Scene* RoomSdf::scene_ = nullptr;
Volume* RoomSdf::volume_ = nullptr;

TEST_F(RoomSdf, ConvergesFrom5cm5degInAtLeast95PercentOfTrials) {
  const auto viewpoints = sim::RoomViewpoints(30);
  std::mt19937 rng(42);
  int successes = 0;
  const int trials = 60;
  double worst_t = 0.0, worst_r = 0.0;
  for (int trial = 0; trial < trials; ++trial) {
    const Pose T_true = viewpoints[static_cast<size_t>(trial % viewpoints.size())];
    const auto points = Frame(T_true, 8);
    const Pose T_init = Perturb(T_true, 0.05, 5.0, rng);
    const RegistrationResult r = RegisterToSdf(*volume_, points, T_init);
    const double et = (r.T_target_source.translation() - T_true.translation()).norm();
    const double er = RotationErrorDeg(r.T_target_source, T_true);
    // Success: within a quarter voxel (5 mm) and 0.25 deg of the truth - noise-level accuracy, far below the start.
    if (et < 0.005 && er < 0.25)
      ++successes;
    else {
      worst_t = std::max(worst_t, et);
      worst_r = std::max(worst_r, er);
    }
  }
  RecordProperty("successes", successes);
  EXPECT_GE(successes, (95 * trials + 99) / 100) << "worst failure: " << worst_t << " m, " << worst_r << " deg";
}

TEST_F(RoomSdf, ReportsResidualAndHessianAtTheTruth) {
  const Pose T_true = sim::RoomViewpoints(30)[5];
  const auto points = Frame(T_true, 4);
  const RegistrationResult r = RegisterToSdf(*volume_, points, T_true);
  EXPECT_TRUE(r.converged);
  EXPECT_GT(r.points_used, points.size() / 2);  // most of a room view lies on observed surface
  EXPECT_LT(r.score, 0.01);                     // noise sigma at <=3.5 m is <= 1.8 cm, mean |sdf| below 1 cm
  EXPECT_GE(r.rmse, r.score);                   // RMS >= mean absolute value
  // The Hessian of a whole-room view constrains all 6 directions.
  Eigen::SelfAdjointEigenSolver<Matrix6d> eig(r.hessian);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
}

TEST_F(RoomSdf, IsDeterministicForAnyThreadCount) {
  const Pose T_true = sim::RoomViewpoints(30)[10];
  const auto points = Frame(T_true, 4);
  std::mt19937 rng(3);
  const Pose T_init = Perturb(T_true, 0.03, 3.0, rng);
  SdfRegistrationConfig c1, c2;
  c1.num_threads = 1;
  c2.num_threads = 2;
  const RegistrationResult a = RegisterToSdf(*volume_, points, T_init, c1);
  const RegistrationResult b = RegisterToSdf(*volume_, points, T_init, c2);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_TRUE(a.T_target_source.matrix() == b.T_target_source.matrix());  // bit-identical
}

TEST_F(RoomSdf, PointsOutsideTheObservedVolumeAreNotUsed) {
  std::vector<Eigen::Vector3d> far_away(100, Eigen::Vector3d(50.0, 50.0, 50.0));
  const RegistrationResult r = RegisterToSdf(*volume_, far_away, Pose::Identity());
  EXPECT_EQ(r.points_used, 0u);
  EXPECT_FALSE(r.converged);
  EXPECT_TRUE(r.T_target_source.isApprox(Pose::Identity()));
}

TEST(RegisterToSdfConfig, RejectsInvalidSettings) {
  Volume volume;
  SdfRegistrationConfig c;
  c.subsampling_levels = {0};
  EXPECT_THROW(RegisterToSdf(volume, {}, Pose::Identity(), c), Error);
  c = {};
  c.max_iterations = 0;
  EXPECT_THROW(RegisterToSdf(volume, {}, Pose::Identity(), c), Error);
}

}  // namespace
}  // namespace voxfuse
