// voxfuse IntegrateScan on the real pair log (20 scans) and on simulated 64x2048 terrain scans, one fresh volume
// per iteration, scans fused in order; truncation 3 voxels. VDBFusion (bench_vdbfusion.cpp) runs on the same
// points and poses in the same process and is the per-ray reference the ratios in bench/run.sh are taken to.
#include <voxfuse/fusion/integrate.hpp>

#include <benchmark/benchmark.h>

#include <memory>

#include "bench_counters.hpp"
#include "bench_frames.hpp"

namespace voxfuse::bench {
namespace {

// Args: voxel size [mm], threads (ScanIntegrationConfig::num_threads).
void VoxfuseLidar(benchmark::State& state, const Scans& (*input)()) {
  const Scans& scans = input();
  if (scans.points_sensor.empty()) return state.SkipWithError("lidar data missing (see stderr)");
  const double voxel = state.range(0) / 1000.0;
  ScanIntegrationConfig config;
  config.min_range_m = kScanMinRange_m, config.max_range_m = kScanMaxRange_m;
  config.num_threads = static_cast<int>(state.range(1));
  size_t updates = 0, leaves = 0, active = 0, memory = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto volume = std::make_unique<Volume>(VolumeConfig{voxel, kTruncVoxels * voxel});
    state.ResumeTiming();
    for (size_t s = 0; s < scans.points_sensor.size(); ++s) {
      const IntegrationStats stats = IntegrateScan(*volume, scans.points_sensor[s], scans.T_world_sensor[s], config);
      updates += stats.voxel_updates, leaves += stats.leaves_touched;
    }
    state.PauseTiming();
    active = volume->ActiveVoxelCount(), memory = volume->MemoryBytes();
    volume.reset();
    state.ResumeTiming();
  }
  SetFusionCounters(state, scans.points, updates, active, memory);
  state.counters["leaves/scan"] =
      static_cast<double>(leaves) / (static_cast<double>(state.iterations()) * scans.points_sensor.size());
}

#ifndef VOXFUSE_HAVE_VDBFUSION
void VdbFusionMissing(benchmark::State& state) {
  state.SkipWithError("VDBFusion peer not built: ../shared/peers/vdbfusion missing (CMake VOXFUSE_VDBFUSION_DIR)");
}
#endif

[[maybe_unused]] const bool kRegistered = [] {
  for (auto [family, input] :
       {std::pair{"BM_Voxfuse_LidarPair", &PairLogScans}, std::pair{"BM_Voxfuse_LidarTerrain", &TerrainScans}}) {
    benchmark::RegisterBenchmark(family, VoxfuseLidar, input)
        ->ArgsProduct({{10, 20, 50, 100}, {1, 2}})
        ->ArgNames({"voxel_mm", "threads"})
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->MeasureProcessCPUTime()  // CPU column = all threads of the process: robust to other jobs on the machine
        ->MinTime(0.5);
  }
#ifndef VOXFUSE_HAVE_VDBFUSION
  for (const char* family : {"BM_VDBFusion_LidarPair", "BM_VDBFusion_LidarTerrain"})
    benchmark::RegisterBenchmark(family, VdbFusionMissing)->Args({100, 1})->ArgNames({"voxel_mm", "threads"});
#endif
  return true;
}();

}  // namespace
}  // namespace voxfuse::bench
