#include <voxfuse/registration/icp.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/kdtree.hpp>
#include <voxfuse/registration/cloud_prep.hpp>
#include <voxfuse/registration/gauss_newton.hpp>

#include <algorithm>
#include <cmath>

#ifdef _OPENMP
#include <omp.h>
#endif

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

/// Target normals computed on first use (a normal is a deterministic function of the target point's
/// neighbourhood, so computing only the matched ones gives the same result as computing all of them).
class LazyNormals {
 public:
  LazyNormals(const PointCloud& target, const KdTree& tree, const IcpConfig& config)
      : target_(target), tree_(tree), config_(config) {
    if (target.HasNormals()) return;
    normals_.assign(target.size(), Eigen::Vector3d::Zero());
    done_.assign(target.size(), 0);
  }
  /// Makes sure every index in `used` has its normal (in parallel, each computed once).
  void Prepare(const std::vector<int>& matches) {
    if (target_.HasNormals()) return;
    std::vector<int> todo;
    for (int j : matches)
      if (j >= 0 && !done_[static_cast<size_t>(j)]) {
        done_[static_cast<size_t>(j)] = 1;
        todo.push_back(j);
      }
    const double radius = 4.0 * config_.max_correspondence_distance_m;
#ifdef _OPENMP
    const int threads = config_.num_threads > 0 ? config_.num_threads : omp_get_max_threads();
#pragma omp parallel for num_threads(threads) schedule(dynamic, 128) if (threads > 1)
#endif
    for (long t = 0; t < static_cast<long>(todo.size()); ++t) {
      const size_t j = static_cast<size_t>(todo[static_cast<size_t>(t)]);
      normals_[j] = PcaNormal(tree_, target_.points, target_.points[j], config_.normal_k_neighbors, radius);
    }
  }
  const Eigen::Vector3d& operator[](int j) const {
    return target_.HasNormals() ? target_.normals[static_cast<size_t>(j)] : normals_[static_cast<size_t>(j)];
  }

 private:
  const PointCloud& target_;
  const KdTree& tree_;
  const IcpConfig& config_;
  std::vector<Eigen::Vector3d> normals_;
  std::vector<char> done_;
};

/// Shared ICP driver: nearest neighbours in parallel, then `prepare(matches)`, then the linear system where
/// `add_pair(q, target_index, kernel, system)` adds the rows of one correspondence.
template <typename Prepare, typename AddPair>
RegistrationResult RunIcp(const PointCloud& source, const PointCloud& target, const KdTree& tree,
                          const Pose& T_init, const IcpConfig& config, Prepare&& prepare, AddPair&& add_pair) {
  RegistrationResult result;
  result.T_target_source = T_init;
  if (source.empty() || target.empty()) return result;
  const std::vector<Eigen::Vector3d> src =
      config.source_voxel_m > 0.0 ? VoxelDownsample(source, config.source_voxel_m).points : source.points;
  const double final_distance = config.final_correspondence_distance_m > 0.0
                                    ? config.final_correspondence_distance_m
                                    : config.max_correspondence_distance_m;
  std::vector<int> matches(src.size());
#ifdef _OPENMP
  const int threads = config.num_threads > 0 ? config.num_threads : omp_get_max_threads();
#endif
  Pose T = T_init;
  LinearSystem last;
  bool converged = false;
  for (double distance = config.max_correspondence_distance_m;;) {
    RobustKernel kernel = config.kernel;
    if (kernel.scale_m <= 0.0) kernel.scale_m = distance;
    // Coarse stages only need to bring the next stage into its basin: their thresholds grow with the distance.
    const double relax = distance / final_distance;
    // ... and use every stride-th source point (coarse-to-fine over points too); the last stages use all.
    const size_t stride = static_cast<size_t>(std::clamp(static_cast<int>(0.5 * relax), 1, 8));
    const size_t count = (src.size() + stride - 1) / stride;
    matches.assign(count, -1);
    converged = false;
    for (int it = 0; it < config.max_iterations; ++it) {
#ifdef _OPENMP
#pragma omp parallel for num_threads(threads) schedule(dynamic, 256) if (threads > 1)
#endif
      for (long i = 0; i < static_cast<long>(count); ++i)
        matches[static_cast<size_t>(i)] = tree.Nearest(T * src[static_cast<size_t>(i) * stride], distance, nullptr);
      prepare(matches);
      last = BuildLinearSystem(
          count, config.num_threads, [] { return 0; },
          [&](int, size_t i, LinearSystem& system) {
            if (matches[i] < 0) return;
            if (add_pair(T * src[i * stride], matches[i], kernel, system)) ++system.points;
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

}  // namespace

RegistrationResult IcpPointToPoint(const PointCloud& source, const PointCloud& target,
                                   const Pose& T_target_source_init, const IcpConfig& config) {
  Validate(config);
  const KdTree tree(target.points);
  return RunIcp(source, target, tree, T_target_source_init, config, [](const std::vector<int>&) {},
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
  const KdTree tree(target.points);
  LazyNormals normals(target, tree, config);
  return RunIcp(source, target, tree, T_target_source_init, config,
                [&](const std::vector<int>& matches) { normals.Prepare(matches); },
                [&](const Eigen::Vector3d& q, int j, const RobustKernel& kernel, LinearSystem& system) {
                  const Eigen::Vector3d& n = normals[j];
                  if (n.squaredNorm() < 0.5) return false;  // no normal could be estimated there
                  const double r = n.dot(q - target.points[static_cast<size_t>(j)]);
                  system.AddRow(PointJacobianRow(n, q), r, kernel.Weight(r));
                  return true;
                });
}

}  // namespace voxfuse
