// voxfuse imu-outliers: fit an outlier detector on an inlier IMU log (or load one) and flag the windows of a test log.
#include "args.hpp"
#include "command.hpp"
#include "json.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/io/atomic_file.hpp>
#include <voxfuse/io/imu_csv.hpp>
#include <voxfuse/outliers/detector.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace voxfuse::cli {
namespace {

namespace fs = std::filesystem;
using outliers::Detector;

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

Detector LoadModel(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw Error(file + ": cannot open model file");
  return outliers::ReadDetector(in, file);
}

int Run(const std::vector<std::string>& raw) {
  Args args(
      "voxfuse imu-outliers (--train TRAIN.csv --method gmm|mahalanobis|kmeans | --model FILE) --test TEST.csv\n"
      "               --out DIR [--window N] [--quantile Q] [--seed S] [--save-model FILE] [--json]",
      {{"train", "inlier IMU log to fit on (EuRoC imu0/data.csv layout)", true, false, ""},
       {"test", "IMU log to flag (same layout)", true, false, ""},
       {"method", "detector: gmm, mahalanobis or kmeans", true, false, ""},
       {"window", "samples per window (a window ends at each sample)", true, false, "200"},
       {"quantile", "threshold = this quantile of the training scores", true, false, "0.995"},
       {"seed", "seed of the k-means++ initialisation (gmm, kmeans)", true, false, "1"},
       {"model", "use this fitted model instead of --train", true, false, ""},
       {"save-model", "write the fitted model here", true, false, ""},
       {"out", "output folder (outliers.csv)", true, false, ""},
       {"json", "print one JSON object", false, false, ""}},
      raw);
  if (args.help()) {
    std::cout << "Window features of the IMU log (per-axis mean and log-variance; per sensor the energy and the\n"
                 "largest step of the first difference and the number of exactly repeated samples), standardised\n"
                 "on the training log, scored by a diagonal Gaussian mixture (3 components, -log density), the\n"
                 "Mahalanobis distance (Ledoit-Wolf shrinkage) or k-means (8 centres, distance to the nearest).\n"
                 "Writes DIR/outliers.csv: timestamp_ns,score,outlier for every test sample; the flag is that of\n"
                 "the window ending at the sample; samples before the first full window have no score and flag 0.\n\n"
              << args.HelpText();
    return 0;
  }
  const auto start = std::chrono::steady_clock::now();
  const bool have_model = args.Has("model");
  if (have_model == args.Has("train")) throw UsageError("give exactly one of --train and --model");
  if (!have_model && !args.Has("method")) throw UsageError("--method is required with --train");
  if (have_model && args.Has("save-model")) throw UsageError("--save-model needs --train (the model is loaded)");
  if (have_model && (args.Has("quantile") || args.Has("seed")))
    throw UsageError("--quantile and --seed apply when fitting; a --model keeps its own threshold");
  const long window = args.GetInt("window");
  if (window < 3) throw UsageError("--window must be >= 3, got " + std::to_string(window));
  const double quantile = args.GetDouble("quantile");
  if (!(quantile > 0 && quantile <= 1)) throw UsageError("--quantile must be in (0, 1]");
  const long seed = args.GetInt("seed");
  if (seed < 0) throw UsageError("--seed must be >= 0");
  outliers::Method method = outliers::Method::kGmm;
  if (args.Has("method")) {
    try {
      method = outliers::ParseMethod(args.Get("method"));
    } catch (const Error&) {
      throw UsageError("--method must be gmm, mahalanobis or kmeans, got '" + args.Get("method") + "'");
    }
  }
  const fs::path out = args.Get("out");
  PrepareOutputDir(out);

  Detector detector;
  double fit_seconds = 0;
  size_t train_samples = 0;
  if (have_model) {
    const std::string file = args.Get("model");
    detector = LoadModel(file);
    if (args.Has("method") && detector.method != method)
      throw Error(file + ": holds a " + outliers::MethodName(detector.method) + " model, --method asks for " +
                  outliers::MethodName(method));
    if (args.Has("window") && detector.features.window != window)
      throw Error(file + ": model windows are " + std::to_string(detector.features.window) +
                  " samples, --window asks for " + std::to_string(window));
  } else {
    const io::ImuLog train = io::ReadEurocImuCsv(args.Get("train"));
    train_samples = train.size();
    if (train.size() <= static_cast<size_t>(window))
      throw Error(args.Get("train") + ": " + std::to_string(train.size()) + " samples, need more than one window of " +
                  std::to_string(window));
    outliers::DetectorConfig config;
    config.method = method;
    config.features.window = static_cast<int>(window);
    config.threshold_quantile = quantile;
    config.gmm.seed = config.kmeans.seed = static_cast<std::uint64_t>(seed);
    const auto fit_start = std::chrono::steady_clock::now();
    detector = outliers::FitDetector(train.samples, config);
    fit_seconds = Seconds(fit_start);
    if (args.Has("save-model")) {
      std::ostringstream text;
      outliers::WriteDetector(text, detector);
      io::WriteFileAtomically(args.Get("save-model"), text.str());
    }
  }

  const std::string test_file = args.Get("test");
  const io::ImuLog test = io::ReadEurocImuCsv(test_file);
  const long w = detector.features.window;
  if (test.size() < static_cast<size_t>(w))
    throw Error(test_file + ": " + std::to_string(test.size()) + " samples, fewer than one window of " +
                std::to_string(w));
  const auto score_start = std::chrono::steady_clock::now();
  const Eigen::VectorXd scores = outliers::ScoreSamples(detector, test.samples);
  const double score_seconds = Seconds(score_start);

  std::string csv = "timestamp_ns,score,outlier\n";
  csv.reserve(csv.size() + test.size() * 48);
  long flagged = 0;
  char number[64];
  for (size_t i = 0; i < test.size(); ++i) {
    csv += std::to_string(test.timestamps_ns[i]);
    if (static_cast<long>(i) < w - 1) {
      csv += ",,0\n";
      continue;
    }
    const double s = scores[static_cast<long>(i) - (w - 1)];
    const bool flag = s > detector.threshold;
    flagged += flag;
    std::snprintf(number, sizeof(number), ",%.9g,%d\n", s, flag ? 1 : 0);
    csv += number;
  }
  fs::create_directories(out);
  io::WriteFileAtomically(out / "outliers.csv", csv);

  const long windows = scores.size();
  if (args.Has("json")) {
    JsonObject json;
    json.Add("method", outliers::MethodName(detector.method))
        .Add("window", static_cast<long long>(w))
        .Add("train_samples", train_samples)
        .Add("test_samples", test.size())
        .Add("windows", static_cast<long long>(windows))
        .Add("flagged", static_cast<long long>(flagged))
        .Add("flagged_fraction", static_cast<double>(flagged) / static_cast<double>(windows))
        .Add("threshold", detector.threshold)
        .Add("threshold_quantile", detector.threshold_quantile)
        .Add("fit_seconds", fit_seconds)
        .Add("score_seconds", score_seconds)
        .Add("total_seconds", Seconds(start))
        .Add("output", (out / "outliers.csv").string());
    std::cout << json.str() << "\n";
  } else {
    std::cout << outliers::MethodName(detector.method) << ": " << flagged << " of " << windows << " windows flagged ("
              << std::fixed << std::setprecision(2) << 100.0 * flagged / windows << " %), threshold "
              << std::setprecision(4) << detector.threshold << "\nwrote " << (out / "outliers.csv").string() << "\n";
  }
  return 0;
}

const bool kRegistered =
    RegisterCommand({"imu-outliers", "flag anomalous windows of an IMU log (GMM, Mahalanobis, k-means)", Run});

}  // namespace
}  // namespace voxfuse::cli
