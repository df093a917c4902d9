// Trajectory accuracy as in the TUM RGB-D benchmark: ATE after rigid alignment and RPE over a frame delta.
#pragma once

#include <voxfuse/core/types.hpp>

#include <utility>
#include <vector>

namespace voxfuse {

/// Least-squares rigid transform (rotation + translation, no scale; Horn / Umeyama) minimising
/// sum |T * from_i - to_i|^2. @throw voxfuse::Error if sizes differ or fewer than 3 pairs are given.
Pose AlignRigid(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to);

struct TrajectoryErrors {
  size_t pairs = 0;                  ///< associated poses evaluated
  Pose T_gt_est = Pose::Identity();  ///< alignment applied to the estimate for the ATE
  double ate_rmse_m = 0.0;           ///< RMSE of aligned position errors [m]
  double ate_mean_m = 0.0;
  double ate_max_m = 0.0;
  int rpe_delta = 1;  ///< frame delta of the relative errors
  size_t rpe_pairs = 0;
  double rpe_trans_rmse_m = 0.0;  ///< RMSE of the translational relative error [m per delta]
  double rpe_rot_rmse_deg = 0.0;  ///< RMSE of the rotational relative error angle [deg per delta]
};

/// Compares pose i of `estimated` with pose i of `ground_truth` (already associated, same length).
/// ATE needs at least 3 poses; with fewer, only the alignment-free numbers are filled in (alignment =
/// identity). @throw voxfuse::Error if the lengths differ, are zero, or rpe_delta < 1.
TrajectoryErrors EvaluateTrajectory(const std::vector<Pose>& estimated, const std::vector<Pose>& ground_truth,
                                    int rpe_delta = 1);

/// Pairs each estimated timestamp with the closest ground-truth timestamp within max_difference_s (both
/// lists sorted ascending); returns (estimated index, ground-truth index) pairs, each gt used at most once.
std::vector<std::pair<size_t, size_t>> AssociateTimestamps(const std::vector<double>& estimated_s,
                                                           const std::vector<double>& ground_truth_s,
                                                           double max_difference_s = 0.02);

}  // namespace voxfuse
