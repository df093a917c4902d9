// Gaussian mixture model fitted by expectation-maximisation; outlier score = negative log density.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace voxfuse::outliers {

struct GmmConfig {
  int components = 3;  ///< >= 1, at most the number of training rows
  /// Diagonal covariances (the default) or full ones. On 1 s windows of a 72 s flight the full model's 3 x 171
  /// covariance entries overfit (22 % of clean test windows flagged, bench/outliers/RESULTS.md); diagonal: 3 %.
  bool diagonal = true;
  /// Added to every covariance diagonal after each M-step [data units^2]; keeps covariances invertible when a
  /// component collapses onto a few (near-)identical rows. 1e-3 in standardised units = 3 % of a unit std.
  double regularisation = 1e-3;
  int max_iterations = 200;
  double tolerance = 1e-6;  ///< stop when the mean log-likelihood per row improves by less than this [nats]
  std::uint64_t seed = 1;   ///< k-means++ initial means; same seed, same data -> same model
  int num_threads = 0;      ///< E-step and scoring; 0 = OpenMP default
};

struct Gmm {
  Eigen::VectorXd weights;                   ///< k mixing weights, sum 1
  std::vector<Eigen::VectorXd> means;        ///< k means (d)
  std::vector<Eigen::MatrixXd> covariances;  ///< k d x d (diagonal ones stored as full matrices)
  bool diagonal = false;
  double mean_log_likelihood = 0;  ///< per training row at convergence [nats]
  int iterations = 0;
};

/// EM started from k-means (k-means++ seeds, 20 Lloyd iterations): each cluster's share, mean and covariance.
/// Deterministic: the E-step is computed per row in parallel, the sums of the M-step serially. @throw voxfuse::Error on
/// invalid config or data.
Gmm FitGmm(const Eigen::MatrixXd& x, const GmmConfig& config);

/// log p(x_i) under the mixture for each row of x [nats] (log-sum-exp over components).
/// @throw voxfuse::Error when the model is empty or dimensions disagree.
Eigen::VectorXd GmmLogDensity(const Gmm& gmm, const Eigen::MatrixXd& x, int num_threads = 0);

}  // namespace voxfuse::outliers
