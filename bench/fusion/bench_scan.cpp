// voxfuse IntegrateScan (projective: range image + leaf update) on ~100k-point simulated lidar scans, against a
// serial per-ray stepping reference that updates each voxel through OpenVDB accessors (the VDBFusion-style
// baseline the issue quotes), in the same binary: threads:0 rows.
#include <voxfuse/fusion/integrate.hpp>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>

#include "bench_frames.hpp"

namespace voxfuse::bench {
namespace {

// Serial per-ray stepping at half-voxel steps over [r - trunc, r + trunc], accessor writes, running average.
void StepRays(Volume& volume, const PointCloud& scan, const Pose& T_world_sensor) {
  auto tsdf = volume.tsdf().getAccessor();
  auto weight = volume.weight().getAccessor();
  const double vs = volume.voxel_size_m(), trunc = volume.truncation_m();
  const Eigen::Vector3d o = T_world_sensor.translation();
  for (const auto& p_s : scan.points) {
    const double r = p_s.norm();
    if (!(r >= 0.5 && r <= 100.0)) continue;
    const Eigen::Vector3d dir = T_world_sensor.linear() * (p_s / r);
    openvdb::Coord last = openvdb::Coord::max();
    for (double t = r - trunc; t <= r + trunc; t += 0.5 * vs) {
      const Eigen::Vector3d q = (o + t * dir) / vs;
      const openvdb::Coord c(static_cast<int>(std::lround(q.x())), static_cast<int>(std::lround(q.y())),
                             static_cast<int>(std::lround(q.z())));
      if (c == last) continue;
      last = c;
      const double sdf = std::min(r - (Eigen::Vector3d(c.x(), c.y(), c.z()) * vs - o).dot(dir), trunc);
      if (sdf < -trunc) continue;
      const float w_old = weight.getValue(c);
      const float d_old = tsdf.getValue(c);
      tsdf.setValue(c, static_cast<float>((d_old * w_old + sdf) / (w_old + 1.0f)));
      weight.setValue(c, std::min(w_old + 1.0f, 256.0f));
    }
  }
}

// Args: voxel size [mm], threads (0 = the serial stepping reference).
void BM_Scan(benchmark::State& state) {
  const Scans& scans = TerrainScans();
  const double voxel = state.range(0) / 1000.0;
  const double trunc = voxel == 0.1 ? 0.3 : kTruncVoxels * voxel;  // the lidar setting: 10 cm / 30 cm
  ScanIntegrationConfig config;
  config.num_threads = static_cast<int>(state.range(1));
  size_t updates = 0, leaves = 0;
  double bytes_per_voxel = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    auto volume = std::make_unique<Volume>(VolumeConfig{voxel, trunc});
    state.ResumeTiming();
    for (size_t s = 0; s < scans.points_sensor.size(); ++s) {
      if (config.num_threads == 0)
        StepRays(*volume, scans.points_sensor[s], scans.T_world_sensor[s]);
      else {
        const IntegrationStats stats = IntegrateScan(*volume, scans.points_sensor[s], scans.T_world_sensor[s], config);
        updates += stats.voxel_updates, leaves += stats.leaves_touched;
      }
    }
    state.PauseTiming();
    bytes_per_voxel = static_cast<double>(volume->MemoryBytes()) / std::max<size_t>(1, volume->ActiveVoxelCount());
    volume.reset();
    state.ResumeTiming();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["scans/s"] = benchmark::Counter(n * scans.points_sensor.size(), benchmark::Counter::kIsRate);
  state.counters["points/s"] = benchmark::Counter(n * scans.points, benchmark::Counter::kIsRate);
  state.counters["voxel_updates/s"] = benchmark::Counter(static_cast<double>(updates), benchmark::Counter::kIsRate);
  state.counters["bytes/voxel"] = bytes_per_voxel;
  state.counters["leaves/scan"] = static_cast<double>(leaves) / (n * scans.points_sensor.size());
  state.counters["points/scan"] = static_cast<double>(scans.points) / scans.points_sensor.size();
}
BENCHMARK(BM_Scan)
    ->ArgsProduct({{10, 20, 50, 100}, {0, 1, 2}})
    ->ArgNames({"voxel_mm", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

}  // namespace
}  // namespace voxfuse::bench
