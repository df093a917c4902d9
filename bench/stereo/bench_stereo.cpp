// Disparity of the real Middlebury 2003 quarter-size pairs (450x375, 64 disparities): voxfuse's default matcher
// against OpenCV 4.6 StereoSGBM (MODE_HH, block 5, P1 = 8*3*25, P2 = 32*3*25, uniqueness 10, speckle 100/2,
// left-right 1 px: the baseline) and StereoBM (block 5, same checks), in one process. Counters: frames/s
// and bad2 (ground-truth pixels with no estimate or an error above 2 px).
#include <bench_data.hpp>

#include <voxfuse/io/image_io.hpp>
#include <voxfuse/stereo/disparity.hpp>
#include <voxfuse/stereo/evaluation.hpp>
#include <voxfuse/stereo/image.hpp>

#include <benchmark/benchmark.h>

#include <map>
#include <string>

using namespace voxfuse;
using namespace voxfuse::stereo;

namespace {

struct Pair {
  RgbImage left, right;
  DisparityImage gt;
};

const char* kScenes[] = {"teddy", "cones"};

const Pair& Load(int scene) {
  static std::map<int, Pair> cache;
  auto it = cache.find(scene);
  if (it != cache.end()) return it->second;
  const auto dir = bench::DataPath(std::string("stereo_disparity_gt/") + kScenes[scene]);
  Pair p{io::ReadRgb(dir / "left.png"), io::ReadRgb(dir / "right.png"),
         ReadDisparityPng(dir / "disp_left_gt.png", 4.0)};
  return cache.emplace(scene, std::move(p)).first->second;
}

void Run(benchmark::State& state, DisparityMethod method, bool reuse = false) {
  const int scene = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  if (!bench::HaveData(std::string("stereo_disparity_gt/") + kScenes[scene])) return state.SkipWithError("dataset missing");
  const Pair& pair = Load(scene);
  DisparityConfig config;
  config.method = method;
  config.num_threads = threads;
  DisparityResult result;
  DisparityWorkspace workspace;
  const GreyImage left = ToGrey(pair.left), right = ToGrey(pair.right);
  for (auto _ : state) {
    // reuse: one workspace for every frame, as a pipeline over a sequence would hold (grey input: the colour
    // conversion is the caller's then).
    result = reuse ? ComputeDisparity(left, right, config, workspace) : ComputeDisparity(pair.left, pair.right, config);
    benchmark::DoNotOptimize(result.disparity.data.data());
  }
  state.SetLabel(kScenes[scene]);
  state.counters["frames/s"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["bad2"] = EvaluateDisparity(result.disparity, pair.gt, 2.0).BadRate();
  state.counters["density"] = EvaluateDisparity(result.disparity, pair.gt, 2.0).Density();
}

// KITTI frames (1241x376 / 1226x370 grey, frame 0 of each clip), the size the stereo pipelines run on, with the
// workspace reused across frames as a pipeline holds it. Counter: matched (share of pixels matched).
const char* kKittiClips[] = {"stereo_vo_kitti01", "stereo_vo_kitti06"};

void RunKitti(benchmark::State& state, DisparityMethod method) {
  const int clip = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  const std::string dir = std::string(kKittiClips[clip]);
  if (!bench::HaveData(dir)) return state.SkipWithError("dataset missing");
  const GreyImage left = ReadGrey(bench::DataPath(dir + "/left/000000.png"));
  const GreyImage right = ReadGrey(bench::DataPath(dir + "/right/000000.png"));
  DisparityConfig config;
  config.method = method;
  config.num_threads = threads;
  config.num_disparities = static_cast<int>(state.range(2));
  DisparityWorkspace workspace;
  DisparityResult result;
  for (auto _ : state) {
    result = ComputeDisparity(left, right, config, workspace);
    benchmark::DoNotOptimize(result.disparity.data.data());
  }
  state.SetLabel(kKittiClips[clip]);
  state.counters["frames/s"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["matched"] = result.MatchedFraction();
}

void BM_Voxfuse_Disparity(benchmark::State& state) { Run(state, DisparityMethod::kVoxfuse); }
void BM_OpenCvSgbm_Kitti(benchmark::State& state) { RunKitti(state, DisparityMethod::kOpenCvSgbm); }
void BM_Voxfuse_Kitti(benchmark::State& state) { RunKitti(state, DisparityMethod::kVoxfuse); }
void BM_OpenCvSgbm_Disparity(benchmark::State& state) { Run(state, DisparityMethod::kOpenCvSgbm); }
void BM_OpenCvBm_Disparity(benchmark::State& state) { Run(state, DisparityMethod::kOpenCvBm); }
void BM_VoxfuseReused_Disparity(benchmark::State& state) { Run(state, DisparityMethod::kVoxfuse, true); }

}  // namespace

// Peers first: bench/run.sh divides each Voxfuse row by the first peer row with the same arguments (SGBM).
#define VOXFUSE_STEREO_BENCH(fn)                                                                          \
  BENCHMARK(fn)->ArgNames({"scene", "threads"})->ArgsProduct({{0, 1}, {1, 2}})->Unit(benchmark::kMillisecond) \
      ->UseRealTime()->MinTime(1.0)
VOXFUSE_STEREO_BENCH(BM_OpenCvSgbm_Disparity);
VOXFUSE_STEREO_BENCH(BM_OpenCvBm_Disparity);
VOXFUSE_STEREO_BENCH(BM_Voxfuse_Disparity);
VOXFUSE_STEREO_BENCH(BM_VoxfuseReused_Disparity);
#define VOXFUSE_KITTI_BENCH(fn)                                                                            \
  BENCHMARK(fn)->ArgNames({"clip", "threads", "disparities"})->ArgsProduct({{0, 1}, {1, 2}, {128}})          \
      ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0)
VOXFUSE_KITTI_BENCH(BM_OpenCvSgbm_Kitti);
VOXFUSE_KITTI_BENCH(BM_Voxfuse_Kitti);

BENCHMARK_MAIN();
