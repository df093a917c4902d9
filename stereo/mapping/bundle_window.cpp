#include "bundle_window.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>

#include <array>
#include <cmath>

namespace voxfuse::stereo {

namespace {

/// (u, v, u_right) of a world point seen by a camera-from-world pose (angle-axis, translation), minus the
/// observation, divided by the feature's scale. Autodiff: the Jacobians are Ceres' job.
struct StereoReprojection {
  double u, v, u_right, inverse_scale;
  double fx, fy, cx, cy, baseline;

  template <class T>
  bool operator()(const T* pose, const T* point, T* residual) const {
    T p[3];
    ceres::AngleAxisRotatePoint(pose, point, p);
    p[0] += pose[3], p[1] += pose[4], p[2] += pose[5];
    const T iz = T(1.0) / p[2];
    residual[0] = (fx * p[0] * iz + cx - u) * inverse_scale;
    residual[1] = (fy * p[1] * iz + cy - v) * inverse_scale;
    residual[2] = (fx * (p[0] - baseline) * iz + cx - u_right) * inverse_scale;
    return true;
  }
};

using Block = std::array<double, 6>;

Block ToBlock(const Pose& T_world_camera) {
  const Pose T = T_world_camera.inverse();
  const Eigen::AngleAxisd aa(T.rotation());
  const Eigen::Vector3d w = aa.angle() * aa.axis();
  return {w.x(), w.y(), w.z(), T.translation().x(), T.translation().y(), T.translation().z()};
}

Pose FromBlock(const Block& b) {
  Pose T = Pose::Identity();
  const Eigen::Vector3d w(b[0], b[1], b[2]);
  const double angle = w.norm();
  if (angle > 0) T.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  T.translation() = Eigen::Vector3d(b[3], b[4], b[5]);
  return T.inverse();
}

size_t InlierCount(const BundleTrack& t) {
  size_t n = 0;
  for (const BundleObservation& o : t.observations) n += o.inlier ? 1 : 0;
  return n;
}

}  // namespace

BundleWindowResult AdjustBundleWindow(std::vector<Pose>& poses, std::vector<BundleTrack>& tracks,
                                      const PinholeCamera& camera, double baseline,
                                      const BundleWindowConfig& config) {
  BundleWindowResult result;
  if (poses.size() < 2) return result;
  std::vector<Block> blocks;
  for (const Pose& T : poses) blocks.push_back(ToBlock(T));
  std::vector<std::array<double, 3>> points(tracks.size());
  for (size_t k = 0; k < tracks.size(); ++k)
    points[k] = {tracks[k].point_world.x(), tracks[k].point_world.y(), tracks[k].point_world.z()};

  const int rounds = config.outlier_px > 0 ? 2 : 1;
  bool solved = false;
  for (int round = 0; round < rounds; ++round) {
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    ceres::HuberLoss huber(config.huber_px);
    result.observations = result.points = 0;
    for (size_t k = 0; k < tracks.size(); ++k) {
      if (InlierCount(tracks[k]) < 2) continue;
      ++result.points;
      for (const BundleObservation& o : tracks[k].observations) {
        if (!o.inlier || o.pose >= poses.size()) continue;
        auto* cost = new ceres::AutoDiffCostFunction<StereoReprojection, 3, 6, 3>(new StereoReprojection{
            o.u, o.v, o.u_right, 1.0 / o.scale, camera.fx, camera.fy, camera.cx, camera.cy, baseline});
        problem.AddResidualBlock(cost, &huber, blocks[o.pose].data(), points[k].data());
        ++result.observations;
      }
    }
    if (result.observations == 0) break;
    if (problem.HasParameterBlock(blocks[0].data())) problem.SetParameterBlockConstant(blocks[0].data());
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_SCHUR;  // points eliminated: a (6 x poses)^2 reduced system
    options.max_num_iterations = config.iterations;
    options.num_threads = 1;  // the same result for any thread count
    options.logging_type = ceres::SILENT;
    options.minimizer_progress_to_stdout = false;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    if (round == 0) result.initial_cost = summary.initial_cost;
    result.final_cost = summary.final_cost;
    solved = summary.IsSolutionUsable();
    if (!solved || round + 1 == rounds) break;
    // Reject the observations the first round could not explain, then solve again without them.
    const double gate2 = config.outlier_px * config.outlier_px;
    for (size_t k = 0; k < tracks.size(); ++k) {
      if (InlierCount(tracks[k]) < 2) continue;
      for (BundleObservation& o : tracks[k].observations) {
        if (!o.inlier || o.pose >= poses.size()) continue;
        const StereoReprojection f{o.u, o.v, o.u_right, 1.0 / o.scale, camera.fx, camera.fy, camera.cx, camera.cy,
                                   baseline};
        double r[3];
        f(blocks[o.pose].data(), points[k].data(), r);
        if (!(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] <= gate2)) o.inlier = false, ++result.rejected;
      }
    }
  }
  if (!solved) return result;
  for (size_t i = 1; i < poses.size(); ++i) poses[i] = FromBlock(blocks[i]);
  for (size_t k = 0; k < tracks.size(); ++k)
    if (InlierCount(tracks[k]) >= 2) tracks[k].point_world = Eigen::Vector3d(points[k][0], points[k][1], points[k][2]);
  return result;
}

}  // namespace voxfuse::stereo
