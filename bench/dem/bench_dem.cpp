// Rasterise + fuse speed of IntegrateCloud on ~130k-point lidar scans at 0.1 m cells, 1 and 2 threads, against a
// naive single-threaded std::unordered_map per-cell Welford baseline in the same binary. No Debian library offers
// this stage, so the baseline is the peer. Memory per observed cell is reported as a counter. "CPU" is the
// process CPU time of all threads, so wall against CPU shows how much of the machine a run really got.
#include <voxfuse/fusion/elevation_integration.hpp>
#include <voxfuse/sim/scene.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace {

using voxfuse::PointCloud;
using voxfuse::Pose;

constexpr double kCell = 0.1;

struct Scans {
  std::vector<PointCloud> clouds;
  std::vector<Pose> poses;
};

/// Four revolutions of a 64-beam lidar (3000 azimuth steps, ~132k points) over the simulator terrain, 1 m apart.
const Scans& TerrainScans() {
  static const Scans scans = [] {
    Scans s;
    const voxfuse::sim::Scene scene = voxfuse::sim::MakeTerrainScene(3);
    voxfuse::sim::LidarConfig lc;
    lc.azimuth_steps = 3000;
    for (int k = 0; k < 4; ++k) {
      Pose T = Pose::Identity();
      T.translation() = Eigen::Vector3d(-2.0 + k, 0.5 * k, voxfuse::sim::TerrainHeight(scene, -2.0 + k, 0.5 * k) + 1.8);
      s.poses.push_back(T);
      s.clouds.push_back(voxfuse::sim::ScanLidar(scene, lc, T, static_cast<std::uint32_t>(k)));
    }
    return s;
  }();
  return scans;
}

/// IntegrateCloud on state.range(0) threads; range(1) = 1 starts every scan on an empty map (all cells new),
/// 0 keeps fusing into the same map (steady state of a rover revisiting its surroundings).
void BM_IntegrateCloud(benchmark::State& state) {
  const Scans& s = TerrainScans();
  voxfuse::CloudIntegrationConfig config;
  config.num_threads = static_cast<int>(state.range(0));
  const bool fresh = state.range(1) == 1;
  voxfuse::ElevationMapConfig mc;
  mc.cell_size_m = kCell;
  voxfuse::ElevationMap map(mc);
  for (size_t k = 0; k < s.clouds.size(); ++k) voxfuse::IntegrateCloud(map, s.clouds[k], s.poses[k], 0.0, config);
  size_t points = 0, scan = 0;
  for (auto _ : state) {
    if (fresh) {
      state.PauseTiming();
      map = voxfuse::ElevationMap(mc);
      state.ResumeTiming();
    }
    const auto stats = voxfuse::IntegrateCloud(map, s.clouds[scan], s.poses[scan], 1.0, config);
    benchmark::DoNotOptimize(stats.points_fused);
    points += s.clouds[scan].size();
    scan = (scan + 1) % s.clouds.size();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(points));
  state.counters["points_per_scan"] = static_cast<double>(s.clouds[0].size());
  state.counters["cells"] = static_cast<double>(map.size());
  state.counters["bytes_per_cell"] = static_cast<double>(map.MemoryBytes()) / static_cast<double>(map.size());
}
BENCHMARK(BM_IntegrateCloud)
    ->ArgNames({"threads", "fresh"})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->MinTime(1.0);

/// The naive baseline: per point, world transform, cell key, hash-map look-up, Welford update (mean, M2, min,
/// max, count, time), single-threaded.
struct NaiveCell {
  double mean = 0, m2 = 0;
  float lo = 0, hi = 0;
  std::uint32_t count = 0;
  double time = 0;
};

void NaiveIntegrate(std::unordered_map<std::uint64_t, NaiveCell>& map, const PointCloud& cloud, const Pose& T,
                    double time) {
  for (const Eigen::Vector3d& p_sensor : cloud.points) {
    const Eigen::Vector3d p = T * p_sensor;
    const auto i = static_cast<std::int32_t>(std::floor(p.x() / kCell));
    const auto j = static_cast<std::int32_t>(std::floor(p.y() / kCell));
    NaiveCell& c =
        map[(static_cast<std::uint64_t>(static_cast<std::uint32_t>(i)) << 32) | static_cast<std::uint32_t>(j)];
    const double z = p.z();
    if (c.count == 0) {
      c.lo = c.hi = static_cast<float>(z);
    } else {
      c.lo = std::min(c.lo, static_cast<float>(z));
      c.hi = std::max(c.hi, static_cast<float>(z));
    }
    ++c.count;
    const double delta = z - c.mean;
    c.mean += delta / c.count;
    c.m2 += delta * (z - c.mean);
    c.time = time;
  }
}

void BM_NaiveUnorderedMapWelford(benchmark::State& state) {
  const Scans& s = TerrainScans();
  const bool fresh = state.range(0) == 1;
  std::unordered_map<std::uint64_t, NaiveCell> map;
  for (size_t k = 0; k < s.clouds.size(); ++k) NaiveIntegrate(map, s.clouds[k], s.poses[k], 0.0);
  size_t points = 0, scan = 0;
  for (auto _ : state) {
    if (fresh) {
      state.PauseTiming();
      map = {};
      state.ResumeTiming();
    }
    NaiveIntegrate(map, s.clouds[scan], s.poses[scan], 1.0);
    benchmark::DoNotOptimize(map.size());
    points += s.clouds[scan].size();
    scan = (scan + 1) % s.clouds.size();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(points));
  // Nodes (key + value + next pointer, rounded by malloc to 64 B) plus the bucket array.
  const double bytes = static_cast<double>(map.size()) * 64.0 + static_cast<double>(map.bucket_count()) * sizeof(void*);
  state.counters["bytes_per_cell"] = bytes / static_cast<double>(map.size());
  state.counters["cells"] = static_cast<double>(map.size());
}
BENCHMARK(BM_NaiveUnorderedMapWelford)
    ->ArgNames({"fresh"})
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->MinTime(1.0);

}  // namespace

BENCHMARK_MAIN();
