// The common interface of the three detectors: fit on inlier samples, score windows, threshold, save, load.
#pragma once

#include <voxfuse/outliers/gmm.hpp>
#include <voxfuse/outliers/kmeans.hpp>
#include <voxfuse/outliers/mahalanobis.hpp>
#include <voxfuse/outliers/standardiser.hpp>
#include <voxfuse/outliers/window_features.hpp>

#include <Eigen/Core>

#include <iosfwd>
#include <string>
#include <variant>

namespace voxfuse::outliers {

enum class Method { kGmm, kMahalanobis, kKMeans };

/// "gmm", "mahalanobis", "kmeans".
std::string MethodName(Method method);
/// Inverse of MethodName. @throw voxfuse::Error naming the text otherwise.
Method ParseMethod(const std::string& name);

struct DetectorConfig {
  Method method = Method::kGmm;
  WindowFeatureConfig features;
  double min_scale = 1e-3;  ///< standardiser floor (FitStandardiser)
  GmmConfig gmm;
  MahalanobisConfig mahalanobis;
  KMeansConfig kmeans;
  /// Threshold = this quantile of the training scores (linear interpolation between order statistics), so about
  /// (1 - quantile) of the training windows are flagged. In (0, 1].
  double threshold_quantile = 0.995;
  /// Multiplies the quantile: margin for the drift between training data and new data of the same sensor. >= 1
  /// widens the threshold in score units (scores are distances or negative log densities shifted to be >= 0).
  double threshold_margin = 1.0;
};

/// A fitted detector: a value, copied and stored as a whole.
struct Detector {
  Method method = Method::kGmm;
  WindowFeatureConfig features;
  Standardiser standardiser;
  std::variant<Gmm, MahalanobisModel, KMeansModel> model;
  /// Offset subtracted from GMM scores (-log density) so the training minimum is 0 and the margin scales a
  /// non-negative quantity; 0 for the other methods.
  double score_offset = 0;
  double threshold_quantile = 0.995;
  double threshold_margin = 1.0;
  double threshold = 0;  ///< a window is an outlier when its score > threshold
  int channels = 6;      ///< input channels the detector was fitted on
};

/// Window features of `samples` (N x channels, inliers only), standardised, then the configured model; the
/// threshold from the training scores. @throw voxfuse::Error on invalid config, too few samples (fewer than
/// window + 1) or too few windows for the model.
Detector FitDetector(const Eigen::MatrixXd& samples, const DetectorConfig& config);

/// Score of each standardised feature row: larger = more anomalous; >= 0 on the training data up to rounding.
/// num_threads: GMM and k-means scoring (0 = OpenMP default); the results do not depend on it.
Eigen::VectorXd ScoreFeatures(const Detector& detector, const Eigen::MatrixXd& standardised_features,
                              int num_threads = 0);

/// Score of every complete window of `samples` (row i = window ending at sample i + window - 1).
/// @throw voxfuse::Error when samples has another channel count or fewer rows than one window.
Eigen::VectorXd ScoreSamples(const Detector& detector, const Eigen::MatrixXd& samples, int num_threads = 0);

/// The q-quantile of `values` by linear interpolation between order statistics (q in [0, 1]).
double Quantile(Eigen::VectorXd values, double q);

/// Text model file: a "voxfuse-outlier-model 1" header, then key/value lines; numbers with 17 significant digits
/// so a written detector reads back with identical scores.
void WriteDetector(std::ostream& out, const Detector& detector);
/// @throw voxfuse::Error naming `source` (a file name) when the text is not a model file or is malformed.
Detector ReadDetector(std::istream& in, const std::string& source);

}  // namespace voxfuse::outliers
