// EstimationFromStereo's window refinement (stereo/mapping/pose_window.hpp, private to stereo_mapping): exact
// recovery of perturbed poses from noise-free 3D-3D pairs, robustness to a wrong pair, and the stereo point
// covariance against a numerical Jacobian.
#include "pose_window.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <random>

namespace voxfuse::stereo {
namespace {

Pose MakePose(double yaw_deg, const Eigen::Vector3d& t) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = t;
  return T;
}

double Distance(const Pose& a, const Pose& b) {
  const Pose e = a.inverse() * b;
  return e.translation().norm() + Eigen::AngleAxisd(e.rotation()).angle();
}

// A car-like window: 4 poses 1 m apart turning 2 deg each; 60 world points seen by consecutive frames and by
// frames two apart, expressed in each camera exactly. Starting 5 cm / 1 deg off, Gauss-Newton must return the
// true poses (noise-free, so to solver precision) and leave the anchor untouched.
std::vector<PointPairConstraint> Pairs(const std::vector<Pose>& truth, std::mt19937& rng) {
  std::uniform_real_distribution<double> x(-8, 8), y(-2, 2), z(4, 30);
  std::vector<PointPairConstraint> pairs;
  const Eigen::Matrix3d cov = Eigen::Vector3d(1e-4, 1e-4, 4e-3).asDiagonal();
  for (size_t a = 0; a < truth.size(); ++a)
    for (size_t b = a + 1; b < truth.size() && b <= a + 2; ++b)
      for (int k = 0; k < 60; ++k) {
        const Eigen::Vector3d world = truth[a] * Eigen::Vector3d(x(rng), y(rng), z(rng));
        PointPairConstraint p;
        p.a = a, p.b = b;
        p.p_a = truth[a].inverse() * world, p.p_b = truth[b].inverse() * world;
        p.cov_a = p.cov_b = cov;
        pairs.push_back(p);
      }
  return pairs;
}

TEST(PoseWindow, RecoversPerturbedPosesFromExactPairs) {
  std::mt19937 rng(7);
  std::vector<Pose> truth;
  for (int i = 0; i < 4; ++i) truth.push_back(MakePose(2.0 * i, Eigen::Vector3d(0.05 * i, 0.0, 1.0 * i)));
  const auto pairs = Pairs(truth, rng);
  std::vector<Pose> poses = truth;
  for (size_t i = 1; i < poses.size(); ++i) poses[i] = MakePose(1.0, Eigen::Vector3d(0.05, -0.03, 0.05)) * poses[i];
  PoseWindowConfig config;
  config.iterations = 10;
  const double cost = RefinePoseWindow(poses, pairs, config);
  EXPECT_LT(cost, 1e-6);
  EXPECT_TRUE(poses[0].isApprox(truth[0], 1e-15));
  for (size_t i = 1; i < poses.size(); ++i) EXPECT_LT(Distance(poses[i], truth[i]), 1e-6) << "pose " << i;
}

// One pair 3 m wrong among 300: Huber caps its pull at that of a 2-sigma residual (sigma_z of a pair = 9 cm here),
// shared by the ~120 pairs that tie a pose: ~1.5 mm per pose, ~5 mm summed over the three free ones (bar 1 cm);
// plain least squares shares the whole 3 m: ~25 mm per pose (robust must be below a fifth of it).
TEST(PoseWindow, HuberLimitsAWrongPair) {
  std::mt19937 rng(11);
  std::vector<Pose> truth;
  for (int i = 0; i < 4; ++i) truth.push_back(MakePose(2.0 * i, Eigen::Vector3d(0.0, 0.0, 1.0 * i)));
  auto pairs = Pairs(truth, rng);
  pairs[5].p_b += Eigen::Vector3d(0.0, 0.0, 3.0);
  std::vector<Pose> robust = truth, plain = truth;
  RefinePoseWindow(robust, pairs);
  PoseWindowConfig no_huber;
  no_huber.huber_sigma = 1e9;
  RefinePoseWindow(plain, pairs, no_huber);
  double robust_error = 0, plain_error = 0;
  for (size_t i = 1; i < truth.size(); ++i)
    robust_error += Distance(robust[i], truth[i]), plain_error += Distance(plain[i], truth[i]);
  EXPECT_LT(robust_error, 0.01);
  EXPECT_LT(robust_error, 0.2 * plain_error) << "plain " << plain_error;
}

// Covariance J diag(su^2, sv^2, sd^2) J^T against central differences of the triangulation.
TEST(PoseWindow, StereoPointCovarianceMatchesNumericalJacobian) {
  const PinholeCamera camera{1226, 370, 707.0912, 707.0912, 601.8873, 183.1104};
  const double b = 0.537, u = 900.0, v = 250.0, d = 12.5;
  const auto point = [&](double uu, double vv, double dd) {
    const double z = camera.fx * b / dd;
    return Eigen::Vector3d((uu - camera.cx) * z / camera.fx, (vv - camera.cy) * z / camera.fy, z);
  };
  Eigen::Matrix3d J;
  const double h = 1e-5;
  J.col(0) = (point(u + h, v, d) - point(u - h, v, d)) / (2 * h);
  J.col(1) = (point(u, v + h, d) - point(u, v - h, d)) / (2 * h);
  J.col(2) = (point(u, v, d + h) - point(u, v, d - h)) / (2 * h);
  const Eigen::Matrix3d expected = J * Eigen::Vector3d(0.25, 0.25, 0.09).asDiagonal() * J.transpose();
  const Eigen::Matrix3d got = StereoPointCovariance(u, v, d, camera, b, 0.5, 0.3);
  EXPECT_LT((got - expected).norm(), 1e-6 * expected.norm());
  EXPECT_NEAR(std::sqrt(got(2, 2)), 0.3 * camera.fx * b / (d * d), 1e-9);  // sigma_z = z^2 sigma_d / (f b)
}

}  // namespace
}  // namespace voxfuse::stereo
