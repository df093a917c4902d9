#include <voxfuse/fusion/elevation_integration.hpp>

#include "elevation_map_writer.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <omp.h>

namespace voxfuse {
namespace {

/// floor() for |v| < 2^30 without a libm call (baseline x86-64 has no SSE4.1 round instruction).
inline std::int32_t FloorToInt(double v) {
  const auto t = static_cast<std::int32_t>(v);  // truncates towards zero
  return t - (v < static_cast<double>(t) ? 1 : 0);
}

/// Reused buffers (one set per calling thread) so repeated scans do not reallocate.
struct Scratch {
  std::vector<CellKey> keys;  ///< per point; i == internal::kSkipKey for dropped points
  std::vector<float> z_m, noise_var_m2;
  std::vector<std::int32_t> positions;  ///< per point: its cell in map.cells(), -1 when dropped
  std::vector<std::uint64_t> touched;   ///< one bit per cell position in the scan's position range
};

/// Cells are owned by threads in blocks of this many consecutive positions (2 KB of cells), so two threads
/// never write the same cache line.
constexpr int kOwnerBlockShift = 6;

/// Folds one point into its cell: Welford or 1D Kalman in double, with Mahalanobis gating. Each cell sees its
/// points in input order whatever the thread count, so the map does not depend on it.
inline void FusePoint(ElevationCell& cell, double z, double noise_var, bool kalman, double gate2, double floor2,
                      std::uint32_t gate_min_count, double timestamp_s, size_t& fused, size_t& gated) {
  cell.time_s = timestamp_s;
  if (cell.count == 0 && cell.gated == 0) {
    cell.min_m = cell.max_m = static_cast<float>(z);
  } else {
    cell.min_m = std::min(cell.min_m, static_cast<float>(z));
    cell.max_m = std::max(cell.max_m, static_cast<float>(z));
  }
  const double r = kalman ? std::max(noise_var, 1e-12) : 0.0;
  if (cell.count == 0) {
    cell.mean_m = static_cast<float>(z);
    cell.variance_m2 = static_cast<float>(r);
    cell.count = 1;
    ++fused;
    return;
  }
  double mean = cell.mean_m, var = cell.variance_m2;
  const double innovation = z - mean;
  if (gate2 > 0.0 && cell.count >= gate_min_count && innovation * innovation > gate2 * (var + r + floor2)) {
    ++cell.gated;
    ++gated;
    return;
  }
  if (kalman) {  // K = P / (P + R); mean += K (z - mean); P = (1 - K) P
    const double k = var / (var + r);
    mean += k * innovation;
    var = (1.0 - k) * var;
  } else {  // Welford: M2 = n var; M2' = M2 + delta (z - mean')
    const double n = cell.count, n1 = n + 1.0;
    mean += innovation / n1;
    var = (var * n + innovation * (z - mean)) / n1;
  }
  cell.mean_m = static_cast<float>(mean);
  cell.variance_m2 = static_cast<float>(var);
  ++cell.count;
  ++fused;
}

void ValidateConfig(const CloudIntegrationConfig& c) {
  Require(std::isfinite(c.noise_a_m) && c.noise_a_m >= 0 && std::isfinite(c.noise_b) && c.noise_b >= 0,
          "CloudIntegrationConfig: noise_a_m and noise_b must be finite and >= 0");
  Require(std::isfinite(c.gate_mahalanobis) && c.gate_mahalanobis >= 0,
          "CloudIntegrationConfig.gate_mahalanobis must be >= 0");
  Require(std::isfinite(c.gate_floor_m) && c.gate_floor_m >= 0, "CloudIntegrationConfig.gate_floor_m must be >= 0");
  Require(c.gate_min_count >= 1, "CloudIntegrationConfig.gate_min_count must be >= 1");
  Require(c.min_range_m >= 0 && c.max_range_m > c.min_range_m,
          "CloudIntegrationConfig: need 0 <= min_range_m < max_range_m");
}

}  // namespace

CloudIntegrationStats IntegrateCloud(ElevationMap& map, const PointCloud& points_sensor, const Pose& T_world_sensor,
                                     double timestamp_s, const CloudIntegrationConfig& config,
                                     const std::vector<double>* height_variance_m2) {
  ValidateConfig(config);
  if (height_variance_m2) {
    Require(height_variance_m2->size() == points_sensor.size(),
            "IntegrateCloud: " + std::to_string(height_variance_m2->size()) + " height variances for " +
                std::to_string(points_sensor.size()) + " points");
    for (double v : *height_variance_m2)
      Require(std::isfinite(v) && v >= 0.0, "IntegrateCloud: height variances must be finite and >= 0");
  }
  Require(T_world_sensor.matrix().allFinite(), "IntegrateCloud: T_world_sensor is not finite");
  CloudIntegrationStats stats;
  const size_t n = points_sensor.size();
  stats.points_in = n;
  if (n == 0) return stats;
  Require(n < std::numeric_limits<std::uint32_t>::max(), "IntegrateCloud: more than 2^32 points in one cloud");
  const double cell = map.cell_size_m();
  if (!map.has_origin()) {
    for (const Eigen::Vector3d& p : points_sensor.points) {
      const Eigen::Vector3d w = T_world_sensor * p;
      if (!w.allFinite()) continue;
      map.SetOrigin({std::floor(w.x() / cell) * cell, std::floor(w.y() / cell) * cell, std::floor(w.z())});
      break;
    }
    if (!map.has_origin()) {
      stats.points_dropped = n;
      return stats;
    }
  }
  const int threads = ThreadCount(config.num_threads);
  const bool kalman = config.noise_a_m > 0.0 || config.noise_b > 0.0 || height_variance_m2 != nullptr;
  const Eigen::Vector3d origin = map.origin_world();
  // Local frame = world shifted by -origin, composed in double before any point is touched.
  const Eigen::Matrix3d R = T_world_sensor.linear();
  const Eigen::Vector3d t = T_world_sensor.translation() - origin;
  const Eigen::Vector3d sensor_local = config.sensor_origin_world.value_or(T_world_sensor.translation()) - origin;
  const double inv_cell = 1.0 / cell;
  const bool need_range = kalman || config.min_range_m > 0.0 || std::isfinite(config.max_range_m);
  constexpr double kLimit = 1 << 30;

  static thread_local Scratch scratch;  // per calling thread; OpenMP workers reach it through `s`
  Scratch& s = scratch;
  s.keys.resize(n);
  s.z_m.resize(n);
  s.noise_var_m2.resize(n);
  const auto nn = static_cast<std::int64_t>(n);
  size_t dropped = 0;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(+ : dropped)
  for (std::int64_t q = 0; q < nn; ++q) {
    const Eigen::Vector3d p = R * points_sensor.points[q] + t;
    const double range = need_range ? (p - sensor_local).norm() : 0.0;
    const double u = p.x() * inv_cell, v = p.y() * inv_cell;
    if (!(std::abs(u) < kLimit && std::abs(v) < kLimit && std::isfinite(p.z()) && range >= config.min_range_m &&
          range <= config.max_range_m)) {  // NaN fails every comparison
      s.keys[q].i = internal::kSkipKey;
      ++dropped;
      continue;
    }
    s.keys[q] = {FloorToInt(u), FloorToInt(v)};
    s.z_m[q] = static_cast<float>(p.z());
    const double sigma = config.noise_a_m + config.noise_b * range;
    s.noise_var_m2[q] = static_cast<float>(height_variance_m2 ? (*height_variance_m2)[static_cast<size_t>(q)]
                                                              : sigma * sigma);
  }
  stats.points_dropped = dropped;
  // New cells get positions in input order of their first point: the same map for any thread count.
  const internal::ElevationMapWriter writer(map);
  stats.cells_created = writer.FindOrInsertMany(s.keys, s.positions, threads);

  // Fold: each thread owns blocks of cell positions and visits every point in input order, fusing its own.
  std::vector<ElevationCell>& cells = writer.cells();
  std::int32_t pos_min = std::numeric_limits<std::int32_t>::max(), pos_max = -1;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(min : pos_min) reduction(max : pos_max)
  for (std::int64_t q = 0; q < nn; ++q) {
    const std::int32_t pos = s.positions[q];
    if (pos < 0) continue;
    pos_min = std::min(pos_min, pos);
    pos_max = std::max(pos_max, pos);
  }
  if (pos_max < 0) return stats;
  // Touched-cell bits from a 64-aligned base: each 64-bit word covers one owner block, so only its owner writes it.
  const std::int32_t base = pos_min & ~std::int32_t{63};
  s.touched.assign(static_cast<size_t>((pos_max - base) >> 6) + 1, 0);
  const double gate2 = config.gate_mahalanobis * config.gate_mahalanobis;
  const double floor2 = config.gate_floor_m * config.gate_floor_m;
  const auto gate_min_count = static_cast<std::uint32_t>(config.gate_min_count);
  static_assert(kOwnerBlockShift == 6, "one touched-bit word per owner block");
  size_t fused = 0, gated = 0, touched = 0;
#pragma omp parallel num_threads(threads) reduction(+ : fused, gated, touched)
  {
    const int owner = omp_get_thread_num(), team = omp_get_num_threads();
    for (size_t q = 0; q < n; ++q) {
      const std::int32_t pos = s.positions[q];
      if (pos < 0 || (pos >> kOwnerBlockShift) % team != owner) continue;
      std::uint64_t& word = s.touched[static_cast<size_t>((pos - base) >> 6)];
      const std::uint64_t bit = std::uint64_t{1} << ((pos - base) & 63);
      touched += (word & bit) ? 0 : 1;
      word |= bit;
      FusePoint(cells[static_cast<size_t>(pos)], s.z_m[q], s.noise_var_m2[q], kalman, gate2, floor2, gate_min_count,
                timestamp_s, fused, gated);
    }
  }
  stats.points_fused = fused;
  stats.points_gated = gated;
  stats.cells_touched = touched;
  return stats;
}

}  // namespace voxfuse
