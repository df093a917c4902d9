// The shared Gauss-Newton pieces: SE(3) exponential, Jacobian rows, deterministic reduction, cloud preparation.
#include <voxfuse/core/error.hpp>
#include <voxfuse/registration/cloud_prep.hpp>
#include <voxfuse/registration/gauss_newton.hpp>

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <random>

namespace voxfuse {
namespace {

Eigen::Matrix4d Hat(const Vector6d& d) {
  Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
  X.block<3, 3>(0, 0) << 0, -d[5], d[4], d[5], 0, -d[3], -d[4], d[3], 0;
  X.block<3, 1>(0, 3) = d.head<3>();
  return X;
}

TEST(ExpSe3, MatchesTheMatrixExponential) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (double scale : {1e-10, 1e-4, 0.3, 2.5}) {
    Vector6d d;
    for (int i = 0; i < 6; ++i) d[i] = u(rng) * scale;
    const Eigen::Matrix4d expected = Hat(d).exp();
    EXPECT_TRUE(ExpSe3(d).matrix().isApprox(expected, 1e-10)) << "scale " << scale;
  }
}

TEST(PointJacobianRow, MatchesNumericalDerivativeOfTheLeftPerturbation) {
  const Eigen::Vector3d g(0.3, -0.5, 0.8), q(1.2, -0.7, 2.1);
  const Row6d J = PointJacobianRow(g, q);
  const double h = 1e-6;
  for (int i = 0; i < 6; ++i) {
    Vector6d d = Vector6d::Zero();
    d[i] = h;
    const double numeric = (g.dot(ExpSe3(d) * q) - g.dot(ExpSe3(-d) * q)) / (2 * h);
    EXPECT_NEAR(J[i], numeric, 1e-8);
  }
}

TEST(LinearSystem, AddBlockEqualsThreeRowsOfTheWhitenedResidual) {
  // e^T M e with M = L L^T is the sum of the squares of the rows of L^T e, each with Jacobian L^T [I, -[q]x].
  const Eigen::Vector3d q(0.4, -1.3, 2.2), e(0.01, -0.02, 0.005);
  Eigen::Matrix3d A;
  A << 2.0, 0.3, -0.1, 0.3, 1.5, 0.2, -0.1, 0.2, 0.7;
  const Eigen::Matrix3d M = A * A.transpose();
  const Eigen::Matrix3d L = M.llt().matrixL();
  LinearSystem rows, block;
  for (int a = 0; a < 3; ++a) rows.AddRow(PointJacobianRow(L.col(a), q), L.col(a).dot(e), 0.7);
  block.AddBlock(q, M, e, 0.7, 0.0);
  EXPECT_TRUE(block.FullHessian().isApprox(rows.FullHessian(), 1e-12));
  EXPECT_TRUE(block.b.isApprox(rows.b, 1e-12));
}

TEST(SolveGaussNewton, RecoversAKnownSmallMotionFromPlaneResiduals) {
  // Residuals n.(T p) - d of points on three orthogonal planes: one GN step from identity is exact to first order.
  Vector6d truth;
  truth << 0.01, -0.02, 0.015, 0.004, -0.003, 0.002;
  const Pose T = ExpSe3(truth);
  LinearSystem sys;
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 300; ++i) {
    const int axis = i % 3;
    Eigen::Vector3d p(u(rng), u(rng), u(rng));
    p[axis] = 0.0;  // on plane x_axis = 0 (target); source = T^-1 p so that T * source lies on it
    const Eigen::Vector3d s = T.inverse() * p;
    const Eigen::Vector3d n = Eigen::Vector3d::Unit(axis);
    sys.AddRow(PointJacobianRow(n, s), n.dot(s), 1.0);
  }
  const Vector6d delta = SolveGaussNewton(sys);
  EXPECT_LT((delta - truth).norm(), 1e-3);  // second-order terms of a 2 cm / 0.3 deg motion
}

TEST(BuildLinearSystem, IsBitIdenticalForAnyThreadCount) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> pts(20000);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  auto add = [&](int, size_t i, LinearSystem& s) {
    s.AddRow(PointJacobianRow(pts[i].normalized(), pts[i]), pts[i].x(), 0.5 + 0.5 * std::abs(pts[i].y()));
    ++s.points;
  };
  const LinearSystem a = BuildLinearSystem(
      pts.size(), 1, [] { return 0; }, add);
  const LinearSystem b = BuildLinearSystem(
      pts.size(), 2, [] { return 0; }, add);
  const LinearSystem c = BuildLinearSystem(
      pts.size(), 7, [] { return 0; }, add);
  EXPECT_TRUE(a.H == b.H && a.H == c.H);
  EXPECT_TRUE(a.b == b.b && a.b == c.b);
  EXPECT_EQ(a.points, pts.size());
}

TEST(VoxelDownsample, KeepsOneCentroidPerVoxel) {
  PointCloud c;
  c.points = {{0.01, 0.01, 0.01}, {0.03, 0.03, 0.03}, {0.11, 0.0, 0.0}, {-0.01, 0.0, 0.0}};
  const PointCloud d = VoxelDownsample(c, 0.1);
  ASSERT_EQ(d.size(), 3u);
  // Sorted by voxel key: (-1,0,0), (0,0,0), (1,0,0).
  EXPECT_TRUE(d.points[0].isApprox(Eigen::Vector3d(-0.01, 0, 0)));
  EXPECT_TRUE(d.points[1].isApprox(Eigen::Vector3d(0.02, 0.02, 0.02)));
  EXPECT_TRUE(d.points[2].isApprox(Eigen::Vector3d(0.11, 0, 0)));
}

TEST(CropNearSensor, DropsPointsWithinTheRangeOfTheSensorOnly) {
  PointCloud c;
  c.T_cloud_sensor = Pose(Eigen::Translation3d(1.0, 0.0, 0.0));
  c.points = {{1.5, 0.0, 0.0}, {3.0, 0.0, 0.0}, {1.0, 2.0, 0.0}, {0.0, 0.0, 0.0}, {NAN, 0.0, 0.0}};
  c.normals = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 0}, {1, 0, 0}};
  const PointCloud d = CropNearSensor(c, 1.0);  // distances from the sensor: 0.5, 2, 2, 1, NaN
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d.points[0], Eigen::Vector3d(3.0, 0.0, 0.0));
  EXPECT_EQ(d.points[1], Eigen::Vector3d(1.0, 2.0, 0.0));
  EXPECT_EQ(d.points[2], Eigen::Vector3d(0.0, 0.0, 0.0));  // exactly at the range: kept
  EXPECT_EQ(d.normals[1], Eigen::Vector3d(0.0, 0.0, 1.0));
  ASSERT_TRUE(d.T_cloud_sensor.has_value());
  EXPECT_THROW(CropNearSensor(c, -1.0), Error);
}

}  // namespace
}  // namespace voxfuse
