#include <voxfuse/registration/trajectory_eval.hpp>

#include <voxfuse/core/error.hpp>

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>

namespace voxfuse {

Pose AlignRigid(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to) {
  Require(from.size() == to.size(), "AlignRigid: point lists differ in length");
  Require(from.size() >= 3, "AlignRigid: need at least 3 point pairs");
  const double n = static_cast<double>(from.size());
  Eigen::Vector3d mu_from = Eigen::Vector3d::Zero(), mu_to = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < from.size(); ++i) {
    mu_from += from[i];
    mu_to += to[i];
  }
  mu_from /= n;
  mu_to /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  // sum (to - mu_to)(from - mu_from)^T
  for (size_t i = 0; i < from.size(); ++i) cov.noalias() += (to[i] - mu_to) * (from[i] - mu_from).transpose();
  // Umeyama (1991): R = U S V^T with S = diag(1, 1, det(U V^T)) to exclude reflections.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) S(2, 2) = -1.0;
  Pose T = Pose::Identity();
  T.linear() = svd.matrixU() * S * svd.matrixV().transpose();
  T.translation() = mu_to - T.linear() * mu_from;
  return T;
}

TrajectoryErrors EvaluateTrajectory(const std::vector<Pose>& estimated, const std::vector<Pose>& ground_truth,
                                    int rpe_delta) {
  Require(estimated.size() == ground_truth.size(),
          "EvaluateTrajectory: estimated and ground-truth trajectories differ in length");
  Require(!estimated.empty(), "EvaluateTrajectory: empty trajectory");
  Require(rpe_delta >= 1, "EvaluateTrajectory: rpe_delta must be at least 1");
  TrajectoryErrors e;
  e.pairs = estimated.size();
  e.rpe_delta = rpe_delta;
  std::vector<Eigen::Vector3d> p_est, p_gt;
  for (size_t i = 0; i < estimated.size(); ++i) {
    p_est.push_back(estimated[i].translation());
    p_gt.push_back(ground_truth[i].translation());
  }
  if (e.pairs >= 3) e.T_gt_est = AlignRigid(p_est, p_gt);
  double sum_sq = 0.0, sum = 0.0;
  for (size_t i = 0; i < e.pairs; ++i) {
    const double d = (e.T_gt_est * p_est[i] - p_gt[i]).norm();
    sum_sq += d * d;
    sum += d;
    e.ate_max_m = std::max(e.ate_max_m, d);
  }
  e.ate_rmse_m = std::sqrt(sum_sq / static_cast<double>(e.pairs));
  e.ate_mean_m = sum / static_cast<double>(e.pairs);

  // RPE (Sturm et al. 2012): E_i = (Q_i^-1 Q_{i+d})^-1 (P_i^-1 P_{i+d}).
  double trans_sq = 0.0, rot_sq = 0.0;
  const size_t d = static_cast<size_t>(rpe_delta);
  for (size_t i = 0; i + d < e.pairs; ++i) {
    const Pose rel_gt = ground_truth[i].inverse() * ground_truth[i + d];
    const Pose rel_est = estimated[i].inverse() * estimated[i + d];
    const Pose E = rel_gt.inverse() * rel_est;
    trans_sq += E.translation().squaredNorm();
    const double angle = Eigen::AngleAxisd(E.rotation()).angle() * 180.0 / M_PI;
    rot_sq += angle * angle;
    ++e.rpe_pairs;
  }
  if (e.rpe_pairs > 0) {
    e.rpe_trans_rmse_m = std::sqrt(trans_sq / static_cast<double>(e.rpe_pairs));
    e.rpe_rot_rmse_deg = std::sqrt(rot_sq / static_cast<double>(e.rpe_pairs));
  }
  return e;
}

std::vector<std::pair<size_t, size_t>> AssociateTimestamps(const std::vector<double>& estimated_s,
                                                           const std::vector<double>& ground_truth_s,
                                                           double max_difference_s) {
  std::vector<std::pair<size_t, size_t>> pairs;
  size_t j = 0;
  long last_gt = -1;
  for (size_t i = 0; i < estimated_s.size(); ++i) {
    const double t = estimated_s[i];
    while (j + 1 < ground_truth_s.size() && std::abs(ground_truth_s[j + 1] - t) <= std::abs(ground_truth_s[j] - t)) ++j;
    if (j < ground_truth_s.size() && std::abs(ground_truth_s[j] - t) <= max_difference_s &&
        static_cast<long>(j) != last_gt) {
      pairs.emplace_back(i, j);
      last_gt = static_cast<long>(j);
    }
  }
  return pairs;
}

}  // namespace voxfuse
