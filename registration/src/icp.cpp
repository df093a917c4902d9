#include <voxfuse/registration/icp.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/kdtree.hpp>
#include <voxfuse/core/parallel.hpp>
#include <voxfuse/registration/cloud_prep.hpp>
#include <voxfuse/registration/gauss_newton.hpp>

#include "local_geometry.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

namespace voxfuse {

namespace {

/// The stage fields; with `set`, both distances must be given (> 0), else 0 (derive) is accepted too.
void Validate(const IcpConfig& c, bool set) {
  const double max = c.max_correspondence_distance_m, final = c.final_correspondence_distance_m;
  Require(std::isfinite(max) && (set ? max > 0.0 : max >= 0.0),
          set ? "IcpConfig.max_correspondence_distance_m must be positive"
              : "IcpConfig.max_correspondence_distance_m must be positive (or 0 = derive)");
  Require(std::isfinite(final) && (set ? final > 0.0 : final >= 0.0),
          set ? "IcpConfig.final_correspondence_distance_m must be positive"
              : "IcpConfig.final_correspondence_distance_m must be positive (or 0 = derive)");
  Require(max == 0.0 || final <= max,
          "IcpConfig.final_correspondence_distance_m must be <= max_correspondence_distance_m");
  Require(c.max_iterations > 0, "IcpConfig.max_iterations must be positive");
  Require(c.kernel.scale_m >= 0.0, "IcpConfig.kernel.scale_m must not be negative");
  Require(c.coarse_stride_per_relax > 0.0, "IcpConfig.coarse_stride_per_relax must be positive");
  Require(c.translation_eps_m > 0.0 && c.rotation_eps_rad > 0.0,
          "IcpConfig: translation_eps_m and rotation_eps_rad must be positive");
}

void Validate(const IcpPointToPointConfig& c) {
  Validate(static_cast<const IcpConfig&>(c), false);
  Require(c.source_voxel_m >= 0.0 && std::isfinite(c.source_voxel_m), "IcpConfig.source_voxel_m must be >= 0");
  Require(c.target_voxel_m >= 0.0 && std::isfinite(c.target_voxel_m), "IcpConfig.target_voxel_m must be >= 0");
  Require(c.min_range_m >= 0.0 && std::isfinite(c.min_range_m), "IcpConfig.min_range_m must be >= 0 and finite");
}

void Validate(const IcpPointToPlaneConfig& c) {
  Validate(static_cast<const IcpPointToPointConfig&>(c));
  Require(c.normal_k_neighbors >= 3, "IcpConfig.normal_k_neighbors must be at least 3");
  Require(c.normal_radius_m >= 0.0 && std::isfinite(c.normal_radius_m), "IcpConfig.normal_radius_m must be >= 0");
  Require(c.plane_epsilon > 0.0 && c.plane_epsilon <= 1.0, "IcpConfig.plane_epsilon must be in (0, 1]");
}

/// Finite points of a cloud, evenly sampled down to at most `limit`.
std::vector<Eigen::Vector3d> FiniteSample(const PointCloud& cloud, size_t limit, std::vector<Eigen::Vector3d>& all) {
  all.clear();
  for (const Eigen::Vector3d& p : cloud.points)
    if (p.allFinite()) all.push_back(p);
  std::vector<Eigen::Vector3d> sample;
  const size_t step = std::max<size_t>(1, (all.size() + limit - 1) / limit);
  for (size_t i = 0; i < all.size(); i += step) sample.push_back(all[i]);
  return sample;
}

/// Median distance to the 8th nearest other point over a sample of the cloud (fewer neighbours in clouds of fewer
/// than 9 points) and the bounding-box diagonal; false with fewer than 2 finite points.
bool MeasureScale(const PointCloud& cloud, double& sampling_radius, double& extent) {
  std::vector<Eigen::Vector3d> all;
  const std::vector<Eigen::Vector3d> sample = FiniteSample(cloud, 2000, all);
  if (all.size() < 2) return false;
  Eigen::Vector3d lo = all[0], hi = all[0];
  for (const Eigen::Vector3d& p : all) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  extent = (hi - lo).norm();
  const KdTree tree(all);
  const int k = static_cast<int>(std::min<size_t>(9, all.size()));  // the point itself and its 8 nearest
  std::vector<double> radius;
  std::vector<int> idx;
  std::vector<double> sq;
  for (const Eigen::Vector3d& p : sample) {
    tree.Knn(p, k, idx, sq);
    if (static_cast<int>(sq.size()) == k) radius.push_back(std::sqrt(sq.back()));
  }
  if (radius.empty()) return false;
  std::nth_element(radius.begin(), radius.begin() + radius.size() / 2, radius.end());
  sampling_radius = radius[radius.size() / 2];
  return true;
}

}  // namespace

IcpDerivedDefaults DeriveIcpDefaults(const PointCloud& source, const PointCloud& target,
                                     IcpPointToPointConfig& config) {
  IcpDerivedDefaults d;
  if (config.max_correspondence_distance_m > 0.0 && config.final_correspondence_distance_m > 0.0) return d;
  double s_radius = 0, s_extent = 0, t_radius = 0, t_extent = 0;
  if (!MeasureScale(source, s_radius, s_extent) || !MeasureScale(target, t_radius, t_extent)) return d;
  d.sampling_radius_m = std::max(s_radius, t_radius);
  d.extent_m = std::min(s_extent, t_extent);
  // A cloud of duplicates has radius 0: fall back to a thousandth of the extent so the distances stay positive.
  const double s = d.sampling_radius_m > 0.0 ? d.sampling_radius_m : 1e-3 * std::max(d.extent_m, 1e-6);
  const bool max_unset = config.max_correspondence_distance_m <= 0.0;
  if (config.final_correspondence_distance_m <= 0.0) {
    double final = s;
    if (!max_unset) final = std::min(final, config.max_correspondence_distance_m);
    config.final_correspondence_distance_m = final;
    d.filled.push_back({"final_correspondence_distance_m", final});
  }
  if (max_unset) {
    const double final = config.final_correspondence_distance_m;
    const double max = std::max(final, std::min(0.1 * d.extent_m, 20.0 * s));
    config.max_correspondence_distance_m = max;
    d.filled.push_back({"max_correspondence_distance_m", max});
  }
  return d;
}

IcpDerivedDefaults DeriveIcpDefaults(const PointCloud& source, const PointCloud& target,
                                     IcpPointToPlaneConfig& config) {
  IcpDerivedDefaults d = DeriveIcpDefaults(source, target, static_cast<IcpPointToPointConfig&>(config));
  if (config.normal_radius_m <= 0.0 && config.max_correspondence_distance_m > 0.0) {
    config.normal_radius_m = 4.0 * config.max_correspondence_distance_m;
    d.filled.push_back({"normal_radius_m", config.normal_radius_m});
  }
  return d;
}

namespace {

/// Accumulates wall time per named part of a call (RegistrationResult::seconds_by_stage).
class StageClock {
 public:
  /// Adds the time since the previous Lap (or construction) to `name`.
  void Lap(const char* name) {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    for (auto& [n, v] : parts_)
      if (n == name) {
        v += s;
        return;
      }
    parts_.emplace_back(name, s);
  }
  std::vector<std::pair<std::string, double>> Take() { return std::move(parts_); }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
  std::vector<std::pair<std::string, double>> parts_;
};

/// Target local planes (normal + GICP covariance) computed on first use: each is a deterministic function of the
/// target point's neighbourhood, so computing only the matched ones gives the same result as computing all.
class LazyPlanes {
 public:
  LazyPlanes(const PointCloud& target, const KdTree& tree, const IcpPointToPlaneConfig& config)
      : target_(target), tree_(tree), config_(config) {
    planes_.resize(target.size());
    done_.assign(target.size(), 0);
    if (target.HasNormals()) {  // given normals: the plane covariance follows from them, nothing to compute
      for (size_t j = 0; j < target.size(); ++j)
        planes_[j] = detail::PlaneFromNormal(target.normals[j], config.plane_epsilon);
      done_.assign(target.size(), 1);
    }
  }
  /// Makes sure every matched index has its plane (in parallel, each computed once).
  void Prepare(const std::vector<int>& matches) {
    todo_.clear();
    for (int j : matches)
      if (j >= 0 && !done_[static_cast<size_t>(j)]) {
        done_[static_cast<size_t>(j)] = 1;
        todo_.push_back(j);
      }
    if (todo_.empty()) return;
    const double radius = config_.normal_radius_m;
    const Eigen::Vector3d viewpoint =
        target_.T_cloud_sensor ? Eigen::Vector3d(target_.T_cloud_sensor->translation()) : Eigen::Vector3d::Zero();
    const int threads = ThreadCount(config_.num_threads);
#pragma omp parallel num_threads(threads) if (threads > 1 && todo_.size() > 256)
    {
      std::vector<int> indices;
      std::vector<double> sq_dists;
#pragma omp for schedule(dynamic, 128)
      for (long t = 0; t < static_cast<long>(todo_.size()); ++t) {
        const size_t j = static_cast<size_t>(todo_[static_cast<size_t>(t)]);
        const Eigen::Vector3d& p = target_.points[j];
        detail::LocalPlane lp = detail::ComputeLocalPlane(tree_, target_.points, p, config_.normal_k_neighbors, radius,
                                                          config_.plane_epsilon, indices, sq_dists);
        if (lp.valid && lp.normal.dot(viewpoint - p) < 0.0) lp.normal = -lp.normal;
        planes_[j] = lp;
      }
    }
  }
  const detail::LocalPlane& operator[](int j) const { return planes_[static_cast<size_t>(j)]; }

 private:
  const PointCloud& target_;
  const KdTree& tree_;
  const IcpPointToPlaneConfig& config_;
  std::vector<detail::LocalPlane> planes_;
  std::vector<char> done_;
  std::vector<int> todo_;
};

/// Both clouds as ICP sees them: ego returns cropped (min_range_m), unset distances derived (on the cropped,
/// full-density clouds), both voxel-downsampled when asked (crop and downsampling in one pass when nothing is
/// derived). `empty` = nothing to register.
struct PreparedClouds {
  PointCloud source_own, target_own;
  const PointCloud* source = nullptr;
  const PointCloud* target = nullptr;
  bool empty = true;
};

template <typename Config>
void PrepareClouds(const PointCloud& source, const PointCloud& target, Config& config, StageClock& clock,
                   PreparedClouds& out) {
  out.source = &source;
  out.target = &target;
  double min_range = config.min_range_m;
  const bool derive = !(config.max_correspondence_distance_m > 0.0 && config.final_correspondence_distance_m > 0.0);
  if (min_range > 0.0 && (derive || config.source_voxel_m <= 0.0 || config.target_voxel_m <= 0.0)) {
    out.source_own = CropNearSensor(source, min_range);
    out.target_own = CropNearSensor(target, min_range);
    out.source = &out.source_own;
    out.target = &out.target_own;
    min_range = 0.0;
    clock.Lap("crop");
  }
  DeriveIcpDefaults(*out.source, *out.target, config);  // with both distances set only the PCA radius (no scan)
  if (derive) clock.Lap("derive");
  if (config.max_correspondence_distance_m <= 0.0) return;
  // The two clouds are independent: one thread each (same result for any thread count).
  PointCloud source_down, target_down;
  const int threads = ThreadCount(config.num_threads);
#pragma omp parallel sections num_threads(std::min(threads, 2)) if (threads > 1)
  {
#pragma omp section
    if (config.source_voxel_m > 0.0) source_down = VoxelDownsample(*out.source, config.source_voxel_m, min_range);
#pragma omp section
    if (config.target_voxel_m > 0.0) target_down = VoxelDownsample(*out.target, config.target_voxel_m, min_range);
  }
  if (config.source_voxel_m > 0.0) {
    out.source_own = std::move(source_down);
    out.source = &out.source_own;
  }
  if (config.target_voxel_m > 0.0) {
    out.target_own = std::move(target_down);
    out.target = &out.target_own;
  }
  if (config.source_voxel_m > 0.0 || config.target_voxel_m > 0.0) clock.Lap("downsample");
  out.empty = out.source->empty() || out.target->empty();
}

/// Source local planes (for the objectives that need them): given normals, else PCA in the source itself.
std::vector<detail::LocalPlane> SourcePlanes(const PointCloud& cloud, const IcpPointToPlaneConfig& config,
                                             StageClock& clock) {
  std::vector<detail::LocalPlane> planes;
  if (cloud.HasNormals()) {
    planes.reserve(cloud.size());
    for (const Eigen::Vector3d& n : cloud.normals) planes.push_back(detail::PlaneFromNormal(n, config.plane_epsilon));
    clock.Lap("planes");
    return planes;
  }
  const KdTree tree(cloud.points);
  clock.Lap("kdtree");
  const Eigen::Vector3d viewpoint =
      cloud.T_cloud_sensor ? Eigen::Vector3d(cloud.T_cloud_sensor->translation()) : Eigen::Vector3d::Zero();
  planes = detail::ComputeLocalPlanes(tree, cloud.points, config.normal_k_neighbors, config.normal_radius_m,
                                      config.plane_epsilon, viewpoint, config.num_threads);
  clock.Lap("planes");
  return planes;
}

/// Shared ICP driver: nearest neighbours in parallel, then `prepare(matches)`, then the linear system where
/// `add_pair(T, source_index, target_index, kernel, system)` adds the rows of one correspondence.
template <typename Prepare, typename AddPair>
RegistrationResult RunIcp(const std::vector<Eigen::Vector3d>& src, const PointCloud& target, const KdTree& tree,
                          const Pose& T_init, const IcpConfig& config, StageClock& clock, Prepare&& prepare,
                          AddPair&& add_pair) {
  RegistrationResult result;
  result.T_target_source = T_init;
  if (src.empty() || target.empty()) {
    result.seconds_by_stage = clock.Take();
    return result;
  }
  const double final_distance = config.final_correspondence_distance_m;
  std::vector<int> matches(src.size());
  const int threads = ThreadCount(config.num_threads);
  Pose T = T_init, T_previous = T_init;
  LinearSystem last, previous;  // the systems built at T and at the pose before it
  bool converged = false;
  for (double distance = config.max_correspondence_distance_m;;) {
    RobustKernel kernel = config.kernel;
    if (kernel.scale_m <= 0.0) kernel.scale_m = distance;
    // Coarse stages only need to bring the next stage into its basin: their thresholds grow with the distance.
    const double relax = distance / final_distance;
    // ... and use every stride-th source point (coarse-to-fine over points too); the last stages use all.
    const size_t stride =
        static_cast<size_t>(std::clamp(static_cast<int>(config.coarse_stride_per_relax * relax), 1, 8));
    const size_t count = (src.size() + stride - 1) / stride;
    matches.assign(count, -1);
    converged = false;
    for (int it = 0; it < config.max_iterations; ++it) {
#pragma omp parallel for num_threads(threads) schedule(dynamic, 256) if (threads > 1)
      for (long i = 0; i < static_cast<long>(count); ++i) {
        const Eigen::Vector3d q = T * src[static_cast<size_t>(i) * stride];
        int& match = matches[static_cast<size_t>(i)];
        match = tree.Nearest(q, distance, match, nullptr);  // warm-started by the previous match (same answer)
      }
      clock.Lap("correspondences");
      prepare(matches);
      clock.Lap("planes");
      last = BuildLinearSystem(
          count, config.num_threads, [] { return 0; },
          [&](int, size_t i, LinearSystem& system) {
            if (matches[i] < 0) return;
            if (add_pair(T, i * stride, matches[i], kernel, system)) ++system.points;
          });
      ++result.iterations;
      if (last.points < 6) {
        clock.Lap("solve");
        break;
      }
      const Vector6d delta = SolveGaussNewton(last);
      const Pose T_next = ExpSe3(delta) * T;
      clock.Lap("solve");
      const double translation_eps = relax * config.translation_eps_m, rotation_eps = relax * config.rotation_eps_rad;
      if (SmallUpdate(delta, translation_eps, rotation_eps)) {
        T = T_next;
        converged = true;
        break;
      }
      // A 2-cycle: one nearest neighbour flips back and forth, so each step undoes the one before (seen on
      // voxel-downsampled clouds). It is a fixed point of the correspondences: keep the pose of the two with
      // the lower mean residual.
      if (it > 0 && (T_next.translation() - T_previous.translation()).norm() < translation_eps &&
          Eigen::AngleAxisd(T_next.linear() * T_previous.linear().transpose()).angle() < rotation_eps) {
        const auto mean = [](const LinearSystem& s) { return s.sum_abs_residual / static_cast<double>(s.points); };
        if (previous.points >= 6 && mean(previous) < mean(last)) T = T_next, last = previous;
        converged = true;
        break;
      }
      T_previous = T, previous = last;
      T = T_next;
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
  result.seconds_by_stage = clock.Take();
  return result;
}

}  // namespace

RegistrationResult IcpPointToPoint(const PointCloud& source_in, const PointCloud& target_in,
                                   const Pose& T_target_source_init, const IcpPointToPointConfig& config_in) {
  Validate(config_in);
  StageClock clock;
  IcpPointToPointConfig config = config_in;
  PreparedClouds clouds;
  PrepareClouds(source_in, target_in, config, clock, clouds);
  if (clouds.empty) {
    RegistrationResult r;
    r.T_target_source = T_target_source_init;
    r.seconds_by_stage = clock.Take();
    return r;
  }
  const PointCloud& target = *clouds.target;
  const KdTree tree(target.points);
  clock.Lap("kdtree");
  const std::vector<Eigen::Vector3d>& src = clouds.source->points;
  return RunIcp(
      src, target, tree, T_target_source_init, config, clock, [](const std::vector<int>&) {},
      [&](const Pose& T, size_t i, int j, const RobustKernel& kernel, LinearSystem& system) {
        const Eigen::Vector3d q = T * src[i];
        const Eigen::Vector3d e = q - target.points[static_cast<size_t>(j)];
        const double w = kernel.Weight(e.norm());
        // Three rows (one per axis), r_a = e_a with Jacobian e_a^T [I, -[q]x]; statistics below use
        // the Euclidean distance, so they are corrected after the rows are added.
        const size_t rows = system.rows;
        const double abs_before = system.sum_abs_residual, sq_before = system.sum_sq_residual;
        for (int a = 0; a < 3; ++a) system.AddRow(PointJacobianRow(Eigen::Vector3d::Unit(a), q), e[a], w);
        system.rows = rows + 3;
        system.sum_abs_residual = abs_before + e.norm();
        system.sum_sq_residual = sq_before + e.squaredNorm();
        return true;
      });
}

RegistrationResult IcpPointToPlane(const PointCloud& source_in, const PointCloud& target_in,
                                   const Pose& T_target_source_init, const IcpPointToPlaneConfig& config_in) {
  Validate(config_in);
  StageClock clock;
  IcpPointToPlaneConfig config = config_in;
  PreparedClouds clouds;
  PrepareClouds(source_in, target_in, config, clock, clouds);
  if (clouds.empty) {
    RegistrationResult r;
    r.T_target_source = T_target_source_init;
    r.seconds_by_stage = clock.Take();
    return r;
  }
  const PointCloud& target = *clouds.target;
  const KdTree tree(target.points);
  clock.Lap("kdtree");
  LazyPlanes planes(target, tree, config);
  const PlaneObjective objective = config.plane_objective;
  const bool source_planes = objective != PlaneObjective::kPointToPlane;
  const std::vector<Eigen::Vector3d>& src = clouds.source->points;
  const std::vector<detail::LocalPlane> src_planes =
      source_planes ? SourcePlanes(*clouds.source, config, clock) : std::vector<detail::LocalPlane>{};
  const auto prepare = [&](const std::vector<int>& matches) { planes.Prepare(matches); };
  return RunIcp(src, target, tree, T_target_source_init, config, clock, prepare,
                [&](const Pose& T, size_t i, int j, const RobustKernel& kernel, LinearSystem& system) {
                  const detail::LocalPlane& pt = planes[j];
                  if (!pt.valid) return false;  // no plane could be estimated there
                  const Eigen::Vector3d q = T * src[i];
                  const Eigen::Vector3d e = q - target.points[static_cast<size_t>(j)];
                  if (objective == PlaneObjective::kPointToPlane) {
                    const double r = pt.normal.dot(e);
                    system.AddRow(PointJacobianRow(pt.normal, q), r, kernel.Weight(r));
                    return true;
                  }
                  const detail::LocalPlane& ps = src_planes[i];
                  if (!ps.valid) return false;
                  const Eigen::Matrix3d R = T.linear();
                  if (objective == PlaneObjective::kSymmetric) {
                    Eigen::Vector3d n = R * ps.normal;
                    if (n.dot(pt.normal) < 0.0) n = -n;
                    n += pt.normal;
                    const double r = n.dot(e);
                    // Residual along the averaged normal; the Jacobian of the normal's rotation is neglected (its
                    // effect vanishes at the optimum, where r = 0), as in the linearised symmetric objective.
                    system.AddRow(PointJacobianRow(n, q), r, kernel.Weight(0.5 * r));
                    return true;
                  }
                  const Eigen::Matrix3d C = pt.cov + R * ps.cov * R.transpose();
                  const Eigen::Matrix3d M = C.inverse();
                  system.AddBlock(q, M, e, kernel.Weight(e.norm()), pt.normal.dot(e));
                  return true;
                });
}

RegistrationResult IcpPointToPlane(const std::vector<Eigen::Vector3d>& source, const PointCloud& target,
                                   const KdTree& target_tree, const Pose& T_target_source_init,
                                   const IcpConfig& config) {
  Validate(config, true);
  Require(target.HasNormals(), "IcpPointToPlane: the target cloud has no normals");
  StageClock clock;
  return RunIcp(
      source, target, target_tree, T_target_source_init, config, clock, [](const std::vector<int>&) {},
      [&](const Pose& T, size_t i, int j, const RobustKernel& kernel, LinearSystem& system) {
        const Eigen::Vector3d& n_raw = target.normals[static_cast<size_t>(j)];
        if (!(n_raw.squaredNorm() >= 0.5)) return false;  // no plane there
        const Eigen::Vector3d n = n_raw.normalized();
        const Eigen::Vector3d q = T * source[i];
        const double r = n.dot(q - target.points[static_cast<size_t>(j)]);
        system.AddRow(PointJacobianRow(n, q), r, kernel.Weight(r));
        return true;
      });
}

}  // namespace voxfuse
