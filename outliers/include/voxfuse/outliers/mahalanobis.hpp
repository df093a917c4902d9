// Mahalanobis distance to a single Gaussian with a Ledoit-Wolf shrinkage covariance.
#pragma once

#include <Eigen/Core>

namespace voxfuse::outliers {

struct MahalanobisConfig {
  /// Weight of the scaled identity (trace(S)/d) I in the covariance, in [0, 1]; negative = the Ledoit-Wolf (2004)
  /// optimal weight estimated from the data. Shrinkage keeps the covariance well conditioned when training rows
  /// are few or strongly correlated (overlapping windows).
  double shrinkage = -1;
};

struct MahalanobisModel {
  Eigen::VectorXd mean;        ///< d
  Eigen::MatrixXd covariance;  ///< d x d, the shrunk covariance (maximum-likelihood S before shrinkage)
  double shrinkage = 0;        ///< weight actually used
};

/// @throw voxfuse::Error when x has fewer than 2 rows or shrinkage > 1.
MahalanobisModel FitMahalanobis(const Eigen::MatrixXd& x, const MahalanobisConfig& config = {});

/// Squared Mahalanobis distance (x - mean)^T C^-1 (x - mean) of each row: chi-square with d degrees of freedom
/// for Gaussian data with the model's mean and covariance.
Eigen::VectorXd MahalanobisScore(const MahalanobisModel& model, const Eigen::MatrixXd& x);

}  // namespace voxfuse::outliers
