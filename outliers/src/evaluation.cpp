#include <voxfuse/outliers/evaluation.hpp>

#include <voxfuse/core/error.hpp>

#include <chrono>

namespace voxfuse::outliers {

double Counts::Recall() const {
  const long positives = true_positive + false_negative;
  return positives > 0 ? static_cast<double>(true_positive) / static_cast<double>(positives) : 0.0;
}

double Counts::Precision() const {
  const long flagged = true_positive + false_positive;
  return flagged > 0 ? static_cast<double>(true_positive) / static_cast<double>(flagged) : 1.0;
}

double Counts::CleanFlagRate() const {
  const long clean = false_positive + true_negative;
  return clean > 0 ? static_cast<double>(false_positive) / static_cast<double>(clean) : 0.0;
}

Counts& Counts::operator+=(const Counts& o) {
  true_positive += o.true_positive;
  false_positive += o.false_positive;
  false_negative += o.false_negative;
  true_negative += o.true_negative;
  return *this;
}

Counts CountFlags(const Eigen::VectorXd& scores, double threshold, const std::vector<std::uint8_t>& labels) {
  Require(static_cast<size_t>(scores.size()) == labels.size(), "CountFlags: scores and labels differ in length");
  Counts c;
  for (long i = 0; i < scores.size(); ++i) {
    const bool flag = scores[i] > threshold;
    if (labels[i]) {
      (flag ? c.true_positive : c.false_negative)++;
    } else {
      (flag ? c.false_positive : c.true_negative)++;
    }
  }
  return c;
}

EvaluationResult Evaluate(const Eigen::MatrixXd& samples, const std::vector<Method>& methods,
                          const DetectorConfig& detector, const EvaluationConfig& config) {
  Require(config.train_fraction > 0 && config.train_fraction < 1, "EvaluationConfig::train_fraction must be in (0, 1)");
  const long n = samples.rows();
  const long train_rows = static_cast<long>(config.train_fraction * static_cast<double>(n));
  const int w = detector.features.window;
  Require(train_rows > w && n - train_rows > w,
          "evaluation: log of " + std::to_string(n) + " samples too short to split into train and test windows");
  const Eigen::MatrixXd train = samples.topRows(train_rows);
  const Eigen::MatrixXd test = samples.bottomRows(n - train_rows);
  EvaluationResult result;
  for (Method method : methods) {
    DetectorConfig dc = detector;
    dc.method = method;
    const auto start = std::chrono::steady_clock::now();
    const Detector det = FitDetector(train, dc);
    result.fit_seconds.emplace_back(method,
                                    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    result.clean.emplace_back(method,
                              CountFlags(ScoreSamples(det, test), det.threshold, WindowLabels({}, test.rows(), w)));
    for (int k = 0; k < kFaultKindCount; ++k) {
      const auto kind = static_cast<FaultKind>(k);
      for (std::uint64_t seed : config.seeds) {
        Eigen::MatrixXd faulty = test;
        const auto faults = InjectFaults(faulty, kind, config.faults_per_stream, w, seed, config.faults);
        EvaluationRow row;
        row.method = method;
        row.kind = kind;
        row.seed = seed;
        row.counts = CountFlags(ScoreSamples(det, faulty), det.threshold, WindowLabels(faults, faulty.rows(), w));
        result.rows.push_back(row);
      }
    }
  }
  return result;
}

}  // namespace voxfuse::outliers
