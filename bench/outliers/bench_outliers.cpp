// Throughput of the IMU outlier detectors on the real EuRoC V1_01 log (200 Hz): fit on the first half, score the
// second half (window features + standardisation + model), in samples per second.
#include <bench_data.hpp>

#include <voxfuse/io/imu_csv.hpp>
#include <voxfuse/outliers/detector.hpp>

#include <benchmark/benchmark.h>

using namespace voxfuse;
using namespace voxfuse::outliers;

namespace {

const char* kLog = "euroc_v101_stereo_imu/mav0/imu0/data.csv";

const Eigen::MatrixXd& Samples() {
  static const Eigen::MatrixXd samples = io::ReadEurocImuCsv(bench::DataPath(kLog)).samples;
  return samples;
}

DetectorConfig Config(int method, int threads) {
  DetectorConfig c;
  c.method = static_cast<Method>(method);
  c.gmm.num_threads = c.kmeans.num_threads = threads;
  return c;
}

void BM_Fit(benchmark::State& state) {
  if (!bench::HaveData(kLog)) return state.SkipWithError("dataset missing");
  const Eigen::MatrixXd train = Samples().topRows(Samples().rows() / 2);
  const DetectorConfig config = Config(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  for (auto _ : state) benchmark::DoNotOptimize(FitDetector(train, config));
  state.SetLabel(MethodName(config.method));
  state.counters["samples/s"] =
      benchmark::Counter(static_cast<double>(train.rows()), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_Score(benchmark::State& state) {
  if (!bench::HaveData(kLog)) return state.SkipWithError("dataset missing");
  const long half = Samples().rows() / 2;
  const Eigen::MatrixXd train = Samples().topRows(half), test = Samples().bottomRows(Samples().rows() - half);
  const DetectorConfig config = Config(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const Detector det = FitDetector(train, config);
  const int threads = static_cast<int>(state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(ScoreSamples(det, test, threads));
  state.SetLabel(MethodName(config.method));
  state.counters["samples/s"] =
      benchmark::Counter(static_cast<double>(test.rows()), benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

BENCHMARK(BM_Fit)
    ->ArgNames({"method", "threads"})
    ->ArgsProduct({{0, 1, 2}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Score)
    ->ArgNames({"method", "threads"})
    ->ArgsProduct({{0, 1, 2}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_MAIN();
