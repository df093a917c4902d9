// Point-to-plane ICP on a prebuilt scene kd-tree with warm-started nearest-neighbour queries (DetectPart's
// refinement of every hypothesis on a cloud scene).
#include <voxfuse/recognition/pose_estimation.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>
#include <voxfuse/registration/gauss_newton.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace voxfuse::recognition {

RegistrationResult RefinePointToPlane(const std::vector<Eigen::Vector3d>& source, const PointCloud& target,
                                      const KdTree& target_tree, const Pose& T_init, const IcpConfig& config) {
  Require(target.HasNormals(), "RefinePointToPlane: the target cloud has no normals");
  Require(config.max_correspondence_distance_m > 0.0 && std::isfinite(config.max_correspondence_distance_m),
          "RefinePointToPlane: max_correspondence_distance_m must be positive");
  Require(config.final_correspondence_distance_m >= 0.0 &&
              config.final_correspondence_distance_m <= config.max_correspondence_distance_m,
          "RefinePointToPlane: final_correspondence_distance_m must be in [0, max_correspondence_distance_m]");
  Require(config.max_iterations > 0, "RefinePointToPlane: max_iterations must be positive");
  Require(config.coarse_stride_per_relax > 0.0, "RefinePointToPlane: coarse_stride_per_relax must be positive");
  RegistrationResult result;
  result.T_target_source = T_init;
  if (source.empty() || target.empty()) return result;
  const double final_distance = config.final_correspondence_distance_m > 0.0 ? config.final_correspondence_distance_m
                                                                             : config.max_correspondence_distance_m;
  const int threads = ThreadCount(config.num_threads);
  // Previous match of every source point: the nearest target point within d is also the nearest within
  // min(d, |q - previous match|), a far tighter bound once the pose moves little between steps.
  std::vector<int> previous(source.size(), -1);
  std::vector<int> matches;
  Pose T = T_init;
  LinearSystem last;
  bool converged = false;
  for (double distance = config.max_correspondence_distance_m;;) {
    RobustKernel kernel = config.kernel;
    if (kernel.scale_m <= 0.0) kernel.scale_m = distance;
    const double relax = distance / final_distance;
    const size_t stride =
        static_cast<size_t>(std::clamp(static_cast<int>(config.coarse_stride_per_relax * relax), 1, 8));
    const size_t count = (source.size() + stride - 1) / stride;
    matches.assign(count, -1);
    converged = false;
    for (int it = 0; it < config.max_iterations; ++it) {
#pragma omp parallel for num_threads(threads) schedule(dynamic, 256) if (threads > 1)
      for (long i = 0; i < static_cast<long>(count); ++i) {
        const size_t s = static_cast<size_t>(i) * stride;
        const Eigen::Vector3d q = T * source[s];
        double bound = distance;
        if (previous[s] >= 0) {
          // Slightly above the previous match's distance so that point itself is never cut off by rounding.
          const double d = (target.points[static_cast<size_t>(previous[s])] - q).norm();
          bound = std::min(bound, d * (1.0 + 1e-9) + 1e-12);
        }
        const int j = target_tree.Nearest(q, bound, nullptr);
        matches[static_cast<size_t>(i)] = j;
        if (j >= 0) previous[s] = j;
      }
      last = BuildLinearSystem(
          count, config.num_threads, [] { return 0; },
          [&](int, size_t i, LinearSystem& system) {
            const int j = matches[i];
            if (j < 0) return;
            const Eigen::Vector3d& n_raw = target.normals[static_cast<size_t>(j)];
            if (!(n_raw.squaredNorm() >= 0.5)) return;  // no plane there
            const Eigen::Vector3d n = n_raw.normalized();
            const Eigen::Vector3d q = T * source[i * stride];
            const double r = n.dot(q - target.points[static_cast<size_t>(j)]);
            system.AddRow(PointJacobianRow(n, q), r, kernel.Weight(r));
            ++system.points;
          });
      ++result.iterations;
      if (last.points < 6) break;
      const Vector6d delta = SolveGaussNewton(last);
      T = ExpSe3(delta) * T;
      if (SmallUpdate(delta, relax * config.translation_eps_m, relax * config.rotation_eps_rad)) {
        converged = true;
        break;
      }
    }
    if (distance <= final_distance * (1.0 + 1e-9)) break;
    distance = std::max(final_distance, 0.5 * distance);
  }
  T.linear() = Eigen::Quaterniond(T.rotation()).normalized().toRotationMatrix();
  result.T_target_source = T;
  result.converged = converged && last.points >= 6;
  result.points_used = last.points;
  if (last.points > 0) {
    result.score = last.sum_abs_residual / static_cast<double>(last.points);
    result.rmse = std::sqrt(last.sum_sq_residual / static_cast<double>(last.points));
  }
  result.hessian = last.FullHessian();
  return result;
}

}  // namespace voxfuse::recognition
