// Counters every fusion benchmark reports, so bench/fusion/table.py can put the peers side by side.
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstddef>

namespace voxfuse::bench {

/// points/s: measurements integrated (valid pixels or scan points); voxel_updates/s: running-average updates;
/// active_voxels and bytes/voxel (the integrator's own memory report / its active voxels) of the last iteration.
inline void SetFusionCounters(benchmark::State& state, size_t points_per_iteration, size_t total_updates,
                              size_t active_voxels, size_t memory_bytes) {
  const double n = static_cast<double>(state.iterations());
  state.counters["points/s"] = benchmark::Counter(n * points_per_iteration, benchmark::Counter::kIsRate);
  state.counters["voxel_updates/s"] =
      benchmark::Counter(static_cast<double>(total_updates), benchmark::Counter::kIsRate);
  state.counters["active_voxels"] = static_cast<double>(active_voxels);
  state.counters["bytes/voxel"] =
      static_cast<double>(memory_bytes) / static_cast<double>(std::max<size_t>(1, active_voxels));
}

}  // namespace voxfuse::bench
