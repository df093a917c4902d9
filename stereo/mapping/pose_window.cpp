#include "pose_window.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <cmath>

namespace voxfuse::stereo {

namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

/// exp of a twist (omega, v) applied on the left: rotation by angle-axis, translation v (small steps).
Pose Exp(const Eigen::Matrix<double, 6, 1>& xi) {
  Pose T = Pose::Identity();
  const Eigen::Vector3d w = xi.head<3>();
  const double angle = w.norm();
  if (angle > 1e-12) T.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  T.translation() = xi.tail<3>();
  return T;
}

}  // namespace

Eigen::Matrix3d StereoPointCovariance(double u, double v, double d, const PinholeCamera& camera, double baseline,
                                      double pixel_sigma, double disparity_sigma) {
  const double b = baseline, fx = camera.fx, fy = camera.fy;
  Eigen::Matrix3d J;  // d(X, Y, Z) / d(u, v, d)
  J << b / d, 0, -(u - camera.cx) * b / (d * d),
      0, b * fx / (fy * d), -(v - camera.cy) * b * fx / (fy * d * d),
      0, 0, -fx * b / (d * d);
  const Eigen::Vector3d s(pixel_sigma * pixel_sigma, pixel_sigma * pixel_sigma, disparity_sigma * disparity_sigma);
  return J * s.asDiagonal() * J.transpose();
}

double RefinePoseWindow(std::vector<Pose>& poses, const std::vector<PointPairConstraint>& constraints,
                        const PoseWindowConfig& config) {
  const size_t n = poses.size();
  if (n < 2 || constraints.empty()) return 0.0;
  const int dim = static_cast<int>(6 * (n - 1));  // pose 0 fixed
  double cost = 0.0;
  for (int iteration = 0; iteration < config.iterations; ++iteration) {
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);
    cost = 0.0;
    for (const PointPairConstraint& k : constraints) {
      const Pose& Ta = poses[k.a];
      const Pose& Tb = poses[k.b];
      const Eigen::Vector3d qa = Ta * k.p_a, qb = Tb * k.p_b;
      const Eigen::Vector3d r = qa - qb;
      const Eigen::Matrix3d C = Ta.linear() * k.cov_a * Ta.linear().transpose() +
                                Tb.linear() * k.cov_b * Tb.linear().transpose();
      const Eigen::Matrix3d W = C.inverse();
      const double m2 = r.dot(W * r), m = std::sqrt(m2);
      const double h = config.huber_sigma;
      const double w = m <= h ? 1.0 : h / m;  // Huber as iteratively reweighted least squares
      cost += m <= h ? 0.5 * m2 : h * (m - 0.5 * h);
      // d(T q)/d(xi) for T <- exp(xi) T: [-[Tq]x, I].
      Eigen::Matrix<double, 3, 6> Ja, Jb;
      Ja << -Skew(qa), Eigen::Matrix3d::Identity();
      Jb << Skew(qb), -Eigen::Matrix3d::Identity();
      const int ia = k.a == 0 ? -1 : static_cast<int>(6 * (k.a - 1));
      const int ib = k.b == 0 ? -1 : static_cast<int>(6 * (k.b - 1));
      const Eigen::Matrix3d Ww = w * W;
      if (ia >= 0) {
        H.block<6, 6>(ia, ia) += Ja.transpose() * Ww * Ja;
        g.segment<6>(ia) += Ja.transpose() * Ww * r;
      }
      if (ib >= 0) {
        H.block<6, 6>(ib, ib) += Jb.transpose() * Ww * Jb;
        g.segment<6>(ib) += Jb.transpose() * Ww * r;
      }
      if (ia >= 0 && ib >= 0) {
        H.block<6, 6>(ia, ib) += Ja.transpose() * Ww * Jb;
        H.block<6, 6>(ib, ia) += Jb.transpose() * Ww * Ja;
      }
    }
    // A tiny damping keeps poses without constraints (and the gauge of weakly tied ones) where they are.
    H.diagonal().array() += 1e-9 + 1e-6 * H.diagonal().array();
    const Eigen::VectorXd dx = H.ldlt().solve(-g);
    if (!dx.allFinite()) break;
    for (size_t p = 1; p < n; ++p) poses[p] = Exp(dx.segment<6>(static_cast<int>(6 * (p - 1)))) * poses[p];
    if (dx.norm() < 1e-10) break;
  }
  return cost;
}

}  // namespace voxfuse::stereo
