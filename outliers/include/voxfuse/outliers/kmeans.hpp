// k-means clustering (k-means++ seeding, Lloyd iterations) and its outlier score: distance to the nearest centre.
#pragma once

#include <Eigen/Core>

#include <cstdint>

namespace voxfuse::outliers {

struct KMeansConfig {
  int clusters = 8;          ///< k >= 1, at most the number of training rows
  int max_iterations = 100;  ///< Lloyd iterations (stops earlier when no assignment changes)
  int restarts = 3;          ///< independent k-means++ seedings; the lowest within-cluster sum of squares wins
  std::uint64_t seed = 1;    ///< same seed, same data -> same centres
  int num_threads = 0;       ///< assignment step; 0 = OpenMP default (voxfuse::ThreadCount)
};

struct KMeansModel {
  Eigen::MatrixXd centres;  ///< k x d
  double inertia = 0;       ///< training sum of squared distances to the nearest centre
  int iterations = 0;       ///< Lloyd iterations of the winning restart
};

/// Clusters the rows of x (n x d). Empty clusters are re-seeded at the point farthest from its centre.
/// @throw voxfuse::Error when clusters < 1, clusters > n, or x is empty.
KMeansModel FitKMeans(const Eigen::MatrixXd& x, const KMeansConfig& config);

/// k-means++ seeding alone (D^2 sampling): k distinct rows of x, reproducible for a seed. Used by FitGmm too.
Eigen::MatrixXd KMeansPlusPlusSeeds(const Eigen::MatrixXd& x, int k, std::uint64_t seed);

/// Euclidean distance from each row of x to its nearest centre (same units as x).
Eigen::VectorXd KMeansScore(const KMeansModel& model, const Eigen::MatrixXd& x, int num_threads = 0);

/// Index of the nearest centre for each row of x.
Eigen::VectorXi KMeansAssign(const KMeansModel& model, const Eigen::MatrixXd& x, int num_threads = 0);

}  // namespace voxfuse::outliers
