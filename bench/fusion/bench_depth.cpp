// voxfuse IntegrateDepth on all 150 real 7-Scenes frames: one fresh volume per iteration, frames fused in order;
// Open3D's VoxelBlockGrid (bench_open3d.cpp) runs on the same frames in the same process.
#include <voxfuse/fusion/integrate.hpp>

#include <benchmark/benchmark.h>

#include "bench_counters.hpp"
#include "bench_frames.hpp"

namespace voxfuse::bench {
namespace {

// Args: voxel size [mm], threads.
void BM_Voxfuse_Depth(benchmark::State& state) {
  const DepthFrames& frames = SevenScenesFrames();
  if (frames.depth_m.empty()) return state.SkipWithError("7-Scenes data missing");
  const double voxel = state.range(0) / 1000.0;
  DepthIntegrationConfig config;
  config.max_depth_m = kDepthMax_m;
  config.num_threads = static_cast<int>(state.range(1));
  size_t updates = 0, active = 0, memory = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto volume = std::make_unique<Volume>(VolumeConfig{voxel, kTruncVoxels * voxel});
    state.ResumeTiming();
    for (size_t f = 0; f < frames.depth_m.size(); ++f)
      updates +=
          IntegrateDepth(*volume, frames.depth_m[f], frames.camera, frames.T_world_camera[f], config).voxel_updates;
    state.PauseTiming();
    active = volume->ActiveVoxelCount(), memory = volume->MemoryBytes();
    volume.reset();
    state.ResumeTiming();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["frames/s"] = benchmark::Counter(n * frames.depth_m.size(), benchmark::Counter::kIsRate);
  SetFusionCounters(state, frames.valid_pixels, updates, active, memory);
}
BENCHMARK(BM_Voxfuse_Depth)
    ->ArgsProduct({{10, 20, 50, 100}, {1, 2}})
    ->ArgNames({"voxel_mm", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime()  // CPU column = all threads of the process: robust to other jobs on the machine
    ->MinTime(1.0);

}  // namespace
}  // namespace voxfuse::bench
