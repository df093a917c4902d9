// Prints the IMU outlier evaluation table: train on the first half of the real EuRoC V1_01 IMU log, inject faults
// of each kind into the second half, recall / precision / performance per method and fault kind over seeds.
//   eval_outliers [IMU_CSV] [--seeds N]   (default: $VOXFUSE_DATA_DIR/euroc_v101_stereo_imu/mav0/imu0/data.csv)
#include <bench_data.hpp>

#include <voxfuse/io/imu_csv.hpp>
#include <voxfuse/outliers/evaluation.hpp>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

using namespace voxfuse;
using namespace voxfuse::outliers;

int main(int argc, char** argv) {
  std::string file = bench::DataPath("euroc_v101_stereo_imu/mav0/imu0/data.csv").string();
  int seeds = 5;
  DetectorConfig detector;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--seeds" && has_value) {
      seeds = std::atoi(argv[++i]);
    } else if (a == "--quantile" && has_value) {  // the knobs below are for tuning runs (RESULTS.md)
      detector.threshold_quantile = std::atof(argv[++i]);
    } else if (a == "--margin" && has_value) {
      detector.threshold_margin = std::atof(argv[++i]);
    } else if (a == "--gmm-components" && has_value) {
      detector.gmm.components = std::atoi(argv[++i]);
    } else if (a == "--gmm-regularisation" && has_value) {
      detector.gmm.regularisation = std::atof(argv[++i]);
    } else if (a == "--gmm-full") {
      detector.gmm.diagonal = false;
    } else if (a == "--kmeans-clusters" && has_value) {
      detector.kmeans.clusters = std::atoi(argv[++i]);
    } else if (a == "--shrinkage" && has_value) {
      detector.mahalanobis.shrinkage = std::atof(argv[++i]);
    } else if (a == "--window" && has_value) {
      detector.features.window = std::atoi(argv[++i]);
    } else if (a == "--no-mean") {
      detector.features.mean = false;
    } else if (a == "--no-repeats") {
      detector.features.repeats = false;
    } else if (a == "--no-max-diff") {
      detector.features.log_max_diff = false;
    } else if (a == "--no-diff-var") {
      detector.features.log_diff_energy = false;
    } else if (a == "--variance-only") {
      const int window = detector.features.window;
      detector.features = WindowFeatureConfig{};
      detector.features.window = window;
      detector.features.mean = detector.features.log_diff_energy = detector.features.log_max_diff =
          detector.features.repeats = false;
      detector.features.log_variance = true;
    } else if (a.rfind("--", 0) == 0) {
      std::cerr << "eval_outliers: unknown option " << a << "\n";
      return 2;
    } else {
      file = a;
    }
  }
  try {
    const io::ImuLog log = io::ReadEurocImuCsv(file);
    EvaluationConfig config;
    config.seeds.clear();
    for (int s = 1; s <= seeds; ++s) config.seeds.push_back(static_cast<std::uint64_t>(s));
    const std::vector<Method> methods = {Method::kGmm, Method::kMahalanobis, Method::kKMeans};
    const EvaluationResult r = Evaluate(log.samples, methods, detector, config);
    std::printf("%s: %zu samples; train %.0f %%, %d faults per stream, seeds 1..%d\n\n", file.c_str(), log.size(),
                100 * config.train_fraction, config.faults_per_stream, seeds);
    std::printf("| method | fault kind | recall | precision | performance | min performance over seeds |\n");
    std::printf("|---|---|---|---|---|---|\n");
    for (Method m : methods) {
      double perf_sum = 0;
      int perf_count = 0;
      for (int k = 0; k < kFaultKindCount; ++k) {
        double recall = 0, precision = 0, perf = 0, worst = 1;
        int count = 0;
        for (const auto& row : r.rows) {
          if (row.method != m || row.kind != static_cast<FaultKind>(k)) continue;
          recall += row.counts.Recall();
          precision += row.counts.Precision();
          perf += row.counts.Performance();
          worst = std::min(worst, row.counts.Performance());
          ++count;
        }
        std::printf("| %s | %s | %.3f | %.3f | %.3f | %.3f |\n", MethodName(m).c_str(),
                    FaultKindName(static_cast<FaultKind>(k)).c_str(), recall / count, precision / count, perf / count,
                    worst);
        perf_sum += perf / count;
        ++perf_count;
      }
      std::printf("| %s | **all kinds** | | | **%.3f** | |\n", MethodName(m).c_str(), perf_sum / perf_count);
    }
    std::printf("\n| method | clean test windows flagged | fit time [s] |\n|---|---|---|\n");
    for (size_t i = 0; i < methods.size(); ++i)
      std::printf("| %s | %.2f %% | %.2f |\n", MethodName(methods[i]).c_str(), 100 * r.clean[i].second.CleanFlagRate(),
                  r.fit_seconds[i].second);
  } catch (const std::exception& e) {
    std::cerr << "eval_outliers: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
