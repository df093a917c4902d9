// The lidar peer: VDBFusion's VDBVolume::Integrate (PRBonn/vdbfusion, ../shared/peers/vdbfusion, serial, one
// OpenVDB DDA per ray over [range - trunc, range + trunc], float TSDF and weight grids), constant weight 1 and no
// space carving as vdbfusion_kitti runs it, on the same world-frame points and sensor origins as voxfuse.
#include <VDBVolume.h>

#include <benchmark/benchmark.h>

#include <memory>

#include "bench_counters.hpp"
#include "bench_frames.hpp"

namespace voxfuse::bench {
namespace {

// Args: voxel size [mm], threads (always 1: VDBFusion is serial).
void VdbFusionLidar(benchmark::State& state, const Scans& (*input)()) {
  const Scans& scans = input();
  if (scans.points_world.empty()) return state.SkipWithError("lidar data missing (see stderr)");
  const float voxel = static_cast<float>(state.range(0) / 1000.0);
  const auto weight = [](float) { return 1.0f; };
  size_t updates = 0, active = 0, memory = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto volume = std::make_unique<vdbfusion::VDBVolume>(voxel, static_cast<float>(kTruncVoxels) * voxel, false);
    state.ResumeTiming();
    for (size_t s = 0; s < scans.points_world.size(); ++s)
      volume->Integrate(scans.points_world[s], Eigen::Vector3d(scans.T_world_sensor[s].translation()), weight);
    state.PauseTiming();
    // Every update adds weight 1 (no cap), so the weight sum is the update count.
    double weight_sum = 0.0;
    for (auto it = volume->weights_->cbeginValueOn(); it; ++it) weight_sum += *it;
    updates += static_cast<size_t>(weight_sum);
    active = volume->tsdf_->activeVoxelCount();
    memory = volume->tsdf_->memUsage() + volume->weights_->memUsage();
    volume.reset();
    state.ResumeTiming();
  }
  SetFusionCounters(state, scans.points, updates, active, memory);
}

[[maybe_unused]] const bool kRegistered = [] {
  for (auto [family, input] :
       {std::pair{"BM_VDBFusion_LidarPair", &PairLogScans}, std::pair{"BM_VDBFusion_LidarTerrain", &TerrainScans}}) {
    benchmark::RegisterBenchmark(family, VdbFusionLidar, input)
        ->ArgsProduct({{10, 20, 50, 100}, {1}})
        ->ArgNames({"voxel_mm", "threads"})
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->MeasureProcessCPUTime()
        ->MinTime(0.5);
  }
  return true;
}();

}  // namespace
}  // namespace voxfuse::bench
