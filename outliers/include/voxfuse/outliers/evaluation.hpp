// The evaluation protocol: train on a clean part of a real log, inject faults of each kind into a disjoint part,
// measure recall, precision and their mean per method, fault kind and seed.
#pragma once

#include <voxfuse/outliers/detector.hpp>
#include <voxfuse/outliers/fault_injection.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace voxfuse::outliers {

struct Counts {
  long true_positive = 0, false_positive = 0, false_negative = 0, true_negative = 0;
  double Recall() const;     ///< TP / (TP + FN), 0 when there are no anomalies
  double Precision() const;  ///< TP / (TP + FP), 1 when nothing is flagged
  double Performance() const { return 0.5 * (Recall() + Precision()); }
  double CleanFlagRate() const;  ///< FP / (FP + TN): fraction of clean windows flagged
  Counts& operator+=(const Counts& other);
};

/// Counts of flags (score > threshold) against labels (1 = anomalous window).
Counts CountFlags(const Eigen::VectorXd& scores, double threshold, const std::vector<std::uint8_t>& labels);

struct EvaluationConfig {
  /// Training part: samples [0, train_fraction * N); test part: the rest (disjoint, later in time).
  double train_fraction = 0.5;
  int faults_per_stream = 8;  ///< faults of one kind injected into the test part per (kind, seed)
  std::vector<std::uint64_t> seeds = {1, 2, 3, 4, 5};
  FaultConfig faults;
};

struct EvaluationRow {
  Method method = Method::kGmm;
  FaultKind kind = FaultKind::kImpact;
  std::uint64_t seed = 0;
  Counts counts;
};

struct EvaluationResult {
  std::vector<EvaluationRow> rows;  ///< one per method x kind x seed
  /// Per method: the clean test part (no injection) scored alone: its flag rate is the false-alarm rate.
  std::vector<std::pair<Method, Counts>> clean;
  std::vector<std::pair<Method, double>> fit_seconds;
};

/// Runs the protocol for each method in `methods` (each fitted once with `detector` but that method).
/// @throw voxfuse::Error when the log is too short for the split, window and fault count.
EvaluationResult Evaluate(const Eigen::MatrixXd& samples, const std::vector<Method>& methods,
                          const DetectorConfig& detector, const EvaluationConfig& config);

}  // namespace voxfuse::outliers
