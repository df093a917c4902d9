#include <voxfuse/registration/register_to_sdf.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/registration/gauss_newton.hpp>

#include <cmath>

namespace voxfuse {

namespace {

void Validate(const SdfRegistrationConfig& config) {
  Require(config.max_iterations > 0, "SdfRegistrationConfig.max_iterations must be positive");
  Require(config.kernel.scale_m > 0.0, "SdfRegistrationConfig.kernel.scale_m must be positive");
  Require(config.max_abs_sdf_m >= 0.0, "SdfRegistrationConfig.max_abs_sdf_m must not be negative");
  Require(!config.subsampling_levels.empty(), "SdfRegistrationConfig.subsampling_levels must not be empty");
  for (int s : config.subsampling_levels)
    Require(s > 0, "SdfRegistrationConfig.subsampling_levels must be positive strides");
  Require(config.translation_eps_m >= 0.0 && config.rotation_eps_rad >= 0.0,
          "SdfRegistrationConfig convergence thresholds must not be negative");
}

/// Residual r = sdf(T p), Jacobian = grad^T [I, -[Tp]x], for every stride-th point.
LinearSystem Linearise(const Volume& volume, const std::vector<Eigen::Vector3d>& points, const Pose& T, size_t stride,
                       double max_abs_sdf, const SdfRegistrationConfig& config) {
  const size_t count = (points.size() + stride - 1) / stride;
  return BuildLinearSystem(
      count, config.num_threads, [&] { return SdfSampler(volume); },
      [&](SdfSampler& sampler, size_t i, LinearSystem& system) {
        const Eigen::Vector3d q = T * points[i * stride];
        const auto sample = sampler.Sample(q, config.min_weight);
        if (!sample) return;
        const double r = sample->sdf_m;
        if (!(std::abs(r) < max_abs_sdf)) return;
        const Eigen::Vector3d g = sample->gradient.cast<double>();
        if (!g.allFinite() || g.squaredNorm() < 1e-6) return;
        system.AddRow(PointJacobianRow(g, q), r, config.kernel.Weight(r));
        ++system.points;
      });
}

}  // namespace

RegistrationResult RegisterToSdf(const Volume& volume, const std::vector<Eigen::Vector3d>& points_source,
                                 const Pose& T_world_source_init, const SdfRegistrationConfig& config) {
  Validate(config);
  const double max_abs_sdf = config.max_abs_sdf_m > 0.0 ? config.max_abs_sdf_m : 0.95 * volume.truncation_m();
  RegistrationResult result;
  result.T_target_source = T_world_source_init;
  if (points_source.empty() || volume.empty()) return result;

  Pose T = T_world_source_init;
  LinearSystem last;
  bool converged = false;
  for (size_t level = 0; level < config.subsampling_levels.size(); ++level) {
    const size_t stride = static_cast<size_t>(config.subsampling_levels[level]);
    converged = false;
    for (int it = 0; it < config.max_iterations; ++it) {
      last = Linearise(volume, points_source, T, stride, max_abs_sdf, config);
      ++result.iterations;
      if (last.points < 6) break;  // fewer rows than unknowns: nothing to solve
      const Vector6d delta = SolveGaussNewton(last);
      T = ExpSe3(delta) * T;
      if (SmallUpdate(delta, config.translation_eps_m, config.rotation_eps_rad)) {
        converged = true;
        break;
      }
    }
  }
  // Re-orthonormalise the rotation accumulated over many small updates.
  T.linear() = Eigen::Quaterniond(T.rotation()).normalized().toRotationMatrix();
  result.T_target_source = T;
  result.converged = converged && last.points >= 6;
  result.points_used = last.points;
  if (last.rows > 0) {
    result.score = last.sum_abs_residual / static_cast<double>(last.rows);
    result.rmse = std::sqrt(last.sum_sq_residual / static_cast<double>(last.rows));
  }
  result.hessian = last.FullHessian();
  return result;
}

}  // namespace voxfuse
