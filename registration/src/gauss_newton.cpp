#include <voxfuse/registration/gauss_newton.hpp>

#include <Eigen/Cholesky>

#include <cmath>

namespace voxfuse {

namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace

Pose ExpSe3(const Vector6d& delta) {
  const Eigen::Vector3d rho = delta.head<3>();
  const Eigen::Vector3d phi = delta.tail<3>();
  const double theta = phi.norm();
  const Eigen::Matrix3d W = Skew(phi);
  Eigen::Matrix3d R;
  Eigen::Matrix3d V;
  if (theta < 1e-8) {
    // Second-order Taylor expansions of Rodrigues' formula and of V = I + (1-cos)/t^2 W + (t-sin)/t^3 W^2.
    R = Eigen::Matrix3d::Identity() + W + 0.5 * W * W;
    V = Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 6.0;
  } else {
    const double s = std::sin(theta), c = std::cos(theta);
    const double t2 = theta * theta;
    R = Eigen::Matrix3d::Identity() + (s / theta) * W + ((1.0 - c) / t2) * W * W;
    V = Eigen::Matrix3d::Identity() + ((1.0 - c) / t2) * W + ((theta - s) / (t2 * theta)) * W * W;
  }
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = V * rho;
  return T;
}

Vector6d SolveGaussNewton(const LinearSystem& system) {
  if (system.rows == 0) return Vector6d::Zero();
  Matrix6d H = system.FullHessian();
  if (!H.allFinite() || !system.b.allFinite()) return Vector6d::Zero();
  // Relative damping: negligible for a well-constrained system, keeps unobservable directions at zero step.
  const double damping = 1e-9 * std::max(H.trace(), 1e-12);
  H.diagonal().array() += damping;
  const Vector6d delta = H.ldlt().solve(-system.b);
  return delta.allFinite() ? delta : Vector6d::Zero();
}

}  // namespace voxfuse
