#include "pose_util.hpp"

#include "file_util.hpp"

#include <Eigen/SVD>

#include <cmath>
#include <cstdio>

namespace voxfuse::io::detail {

Pose PoseFromRowMajor(const double* m, int count, const std::filesystem::path& file, const std::string& where) {
  if (count != 12 && count != 16) Fail(file, where + ": expected 12 or 16 numbers, got " + std::to_string(count));
  for (int i = 0; i < count; ++i)
    if (!std::isfinite(m[i])) Fail(file, where + ": pose contains a non-finite number");
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = m[r * 4 + c];
    t[r] = m[r * 4 + 3];
  }
  if (count == 16) {
    const double dev = std::abs(m[12]) + std::abs(m[13]) + std::abs(m[14]) + std::abs(m[15] - 1.0);
    if (dev > 1e-6) Fail(file, where + ": last row of the 4x4 pose must be 0 0 0 1");
  }
  const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthogonality > kRotationTolerance || R.determinant() < 0.0)
    Fail(file, where + ": rotation part is not a rotation (|R^T R - I| = " + std::to_string(orthogonality) +
                   ", det = " + std::to_string(R.determinant()) + ")");
  // Project to the nearest rotation so downstream code gets an exact isometry.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Pose pose = Pose::Identity();
  pose.linear() = orthogonality > 1e-12 ? Eigen::Matrix3d(svd.matrixU() * svd.matrixV().transpose()) : R;
  pose.translation() = t;
  return pose;
}

Pose PoseFromTranslationQuaternion(double tx, double ty, double tz, double qx, double qy, double qz, double qw,
                                   const std::filesystem::path& file, const std::string& where) {
  const double values[] = {tx, ty, tz, qx, qy, qz, qw};
  for (double v : values)
    if (!std::isfinite(v)) Fail(file, where + ": pose contains a non-finite number");
  Eigen::Quaterniond q(qw, qx, qy, qz);
  if (q.norm() < 1e-9) Fail(file, where + ": quaternion has zero length");
  q.normalize();
  Pose pose = Pose::Identity();
  pose.linear() = q.toRotationMatrix();
  pose.translation() = Eigen::Vector3d(tx, ty, tz);
  return pose;
}

std::string FormatExact(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", value);
  return buffer;
}

}  // namespace voxfuse::io::detail
