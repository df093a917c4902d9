// Rigid pose from point correspondences: least squares (Kabsch/Umeyama) and RANSAC over triples.
#pragma once

#include <voxfuse/core/types.hpp>
#include <voxfuse/core/kdtree.hpp>
#include <voxfuse/recognition/matching.hpp>
#include <voxfuse/registration/icp.hpp>
#include <voxfuse/registration/result.hpp>

#include <cstdint>
#include <optional>
#include <vector>

namespace voxfuse::recognition {

/// Least-squares rigid transform T_target_source minimising sum w_i |T p_i - q_i|^2 (Umeyama 1991 without
/// scale, via Eigen's SVD, reflection corrected). Empty weights mean all ones.
/// Returns nullopt with fewer than 3 points or a degenerate (collinear) configuration.
/// @throw voxfuse::Error when the arrays differ in size.
std::optional<Pose> FitRigidTransform(const std::vector<Eigen::Vector3d>& source,
                                      const std::vector<Eigen::Vector3d>& target,
                                      const std::vector<double>& weights = {});

struct RansacConfig {
  int max_iterations = 1000;         ///< triples drawn
  double inlier_threshold_m = 0.01;  ///< |T m - s| below this makes a correspondence an inlier [m]
  size_t min_inliers = 3;            ///< fewer inliers after refitting = failure
  /// A triple is skipped before fitting when a model and scene pairwise distance differ by more than twice
  /// the inlier threshold (rigid motions preserve distances), or when two of its model points are closer
  /// than this [m] (a poorly conditioned fit).
  double min_sample_distance_m = 0.0;
  double early_stop_inlier_ratio = 1.0;  ///< stop once this fraction of correspondences are inliers
  std::uint64_t seed = 0;                ///< triples come from a counter-based generator: same seed, same result
  int num_threads = 1;                   ///< 0 = OpenMP default; result independent of the thread count
};

struct RansacResult {
  bool success = false;
  Pose T_scene_model = Pose::Identity();  ///< refit on all inliers
  std::vector<size_t> inliers;            ///< indices into the correspondences (or subset) passed in
  int iterations = 0;                     ///< triples evaluated
  double inlier_rmse_m = 0.0;
};

/// RANSAC over triples of correspondences (optionally only those listed in `subset`), each hypothesis a
/// Kabsch fit of its triple scored by inlier count (ties: lower summed squared residual); the best is refit
/// on its inliers twice (re-collecting inliers in between).
/// @throw voxfuse::Error on out-of-range indices or a non-positive threshold.
RansacResult EstimatePoseRansac(const std::vector<Eigen::Vector3d>& model_points,
                                const std::vector<Eigen::Vector3d>& scene_points,
                                const std::vector<Correspondence>& correspondences, const RansacConfig& config = {},
                                const std::vector<size_t>& subset = {});

}  // namespace voxfuse::recognition
