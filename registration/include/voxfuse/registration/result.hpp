// The value every registration function returns: the estimated pose plus how well it fits.
#pragma once

#include <voxfuse/core/types.hpp>

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace voxfuse {

struct RegistrationResult {
  Pose T_target_source = Pose::Identity();  ///< maps source points into the target (world) frame
  int iterations = 0;                       ///< Gauss-Newton steps taken (all levels together)
  bool converged = false;                   ///< the last step fell below the convergence thresholds
  size_t points_used = 0;                   ///< points (or correspondences) in the final linearisation
  /// Mean |residual| of the used points in the final linearisation [m]; for point-to-SDF: mean |SDF|.
  double score = 0.0;
  double rmse = 0.0;  ///< sqrt(mean residual^2) of the used points [m]
  /// Final Gauss-Newton J^T W J over the perturbation (translation, rotation) applied on the left in the
  /// target frame; its inverse (times the residual variance) approximates the pose covariance.
  Eigen::Matrix<double, 6, 6> hessian = Eigen::Matrix<double, 6, 6>::Zero();
  /// Wall time of each part of the call [s] by name, in the order run (ICP: "crop", "downsample", "kdtree",
  /// "planes", "correspondences", "solve"; parts not run are left out). Empty for functions that do not time.
  std::vector<std::pair<std::string, double>> seconds_by_stage;
};

}  // namespace voxfuse
