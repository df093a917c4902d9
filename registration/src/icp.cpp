#include <voxfuse/registration/icp.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/registration/cloud_kdtree.hpp>
#include <voxfuse/registration/cloud_prep.hpp>
#include <voxfuse/registration/gauss_newton.hpp>

#include <cmath>

namespace voxfuse {

namespace {

void Validate(const IcpConfig& c) {
  Require(c.max_correspondence_distance_m > 0.0 && std::isfinite(c.max_correspondence_distance_m),
          "IcpConfig.max_correspondence_distance_m must be positive");
  Require(c.final_correspondence_distance_m >= 0.0 &&
              c.final_correspondence_distance_m <= c.max_correspondence_distance_m,
          "IcpConfig.final_correspondence_distance_m must be in [0, max_correspondence_distance_m]");
  Require(c.max_iterations > 0, "IcpConfig.max_iterations must be positive");
  Require(c.kernel.scale_m >= 0.0, "IcpConfig.kernel.scale_m must not be negative");
  Require(c.source_voxel_m >= 0.0, "IcpConfig.source_voxel_m must not be negative");
  Require(c.normal_k_neighbors >= 3, "IcpConfig.normal_k_neighbors must be at least 3");
}

/// Shared ICP driver; `add_pair(q, target_index, kernel, system)` adds the rows of one correspondence.
template <typename AddPair>
RegistrationResult RunIcp(const PointCloud& source, const PointCloud& target, const Pose& T_init,
                          const IcpConfig& config, AddPair&& add_pair) {
  RegistrationResult result;
  result.T_target_source = T_init;
  if (source.empty() || target.empty()) return result;
  const std::vector<Eigen::Vector3d> src =
      config.source_voxel_m > 0.0 ? VoxelDownsample(source, config.source_voxel_m).points : source.points;
  const CloudKdTree tree(target.points);
  const double final_distance = config.final_correspondence_distance_m > 0.0
                                    ? config.final_correspondence_distance_m
                                    : config.max_correspondence_distance_m;
  Pose T = T_init;
  LinearSystem last;
  bool converged = false;
  for (double distance = config.max_correspondence_distance_m;;) {
    RobustKernel kernel = config.kernel;
    if (kernel.scale_m <= 0.0) kernel.scale_m = distance;
    converged = false;
    for (int it = 0; it < config.max_iterations; ++it) {
      last = BuildLinearSystem(
          src.size(), config.num_threads, [] { return 0; },
          [&](int, size_t i, LinearSystem& system) {
            const Eigen::Vector3d q = T * src[i];
            const auto [j, d2] = tree.Nearest(q, distance);
            if (j < 0) return;
            if (add_pair(q, j, kernel, system)) ++system.points;
          });
      ++result.iterations;
      if (last.points < 6) break;
      const Vector6d delta = SolveGaussNewton(last);
      T = ExpSe3(delta) * T;
      if (SmallUpdate(delta, config.translation_eps_m, config.rotation_eps_rad)) {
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

}  // namespace

RegistrationResult IcpPointToPoint(const PointCloud& source, const PointCloud& target,
                                   const Pose& T_target_source_init, const IcpConfig& config) {
  Validate(config);
  return RunIcp(source, target, T_target_source_init, config,
                [&](const Eigen::Vector3d& q, int j, const RobustKernel& kernel, LinearSystem& system) {
                  const Eigen::Vector3d e = q - target.points[static_cast<size_t>(j)];
                  const double w = kernel.Weight(e.norm());
                  // Three rows (one per axis), r_a = e_a with Jacobian e_a^T [I, -[q]x]; statistics below use
                  // the Euclidean distance, so they are corrected after the rows are added.
                  const size_t rows = system.rows;
                  const double abs_before = system.sum_abs_residual, sq_before = system.sum_sq_residual;
                  for (int a = 0; a < 3; ++a)
                    system.AddRow(PointJacobianRow(Eigen::Vector3d::Unit(a), q), e[a], w);
                  system.rows = rows + 3;
                  system.sum_abs_residual = abs_before + e.norm();
                  system.sum_sq_residual = sq_before + e.squaredNorm();
                  return true;
                });
}

RegistrationResult IcpPointToPlane(const PointCloud& source, const PointCloud& target,
                                   const Pose& T_target_source_init, const IcpConfig& config) {
  Validate(config);
  if (source.empty() || target.empty()) return RunIcp(source, target, T_target_source_init, config,
                                                      [](auto&&...) { return false; });
  std::vector<Eigen::Vector3d> estimated;
  if (!target.HasNormals()) {
    RegistrationNormalsConfig nc;
    nc.k_neighbors = config.normal_k_neighbors;
    nc.max_radius_m = std::max(config.max_correspondence_distance_m, 1e-9) * 4.0;
    nc.num_threads = config.num_threads;
    estimated = EstimateRegistrationNormals(target, nc);
  }
  const std::vector<Eigen::Vector3d>& normals = target.HasNormals() ? target.normals : estimated;
  return RunIcp(source, target, T_target_source_init, config,
                [&](const Eigen::Vector3d& q, int j, const RobustKernel& kernel, LinearSystem& system) {
                  const Eigen::Vector3d& n = normals[static_cast<size_t>(j)];
                  if (n.squaredNorm() < 0.5) return false;  // no normal could be estimated there
                  const double r = n.dot(q - target.points[static_cast<size_t>(j)]);
                  system.AddRow(PointJacobianRow(n, q), r, kernel.Weight(r));
                  return true;
                });
}

}  // namespace voxfuse
