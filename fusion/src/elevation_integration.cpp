#include <voxfuse/fusion/elevation_integration.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace voxfuse {
namespace {

int ThreadId() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

int TeamSize() {
#ifdef _OPENMP
  return omp_get_num_threads();
#else
  return 1;
#endif
}

/// floor() for |v| < 2^30 without a libm call (baseline x86-64 has no SSE4.1 round instruction).
inline std::int32_t FloorToInt(double v) {
  const auto t = static_cast<std::int32_t>(v);  // truncates towards zero
  return t - (v < static_cast<double>(t) ? 1 : 0);
}

/// One point after transformation: its cell, height relative to the origin and measurement variance.
struct RasterPoint {
  std::int32_t i, j;
  float z_m, noise_var_m2;
};

/// Sort records: the stable radix sort keeps input order within a cell, so no point index is needed, and the
/// per-cell fold then reads its points sequentially. Welford maps whose key fits 32 bits (a bounding box of up
/// to 2^32 cells) sort 8-byte records, half the memory traffic of the general 16-byte one.
struct KeyedPoint {
  std::uint64_t key;  ///< compact cell key; one past the last cell for dropped points (sorts last)
  float z_m;
  float noise_var_m2;
  static KeyedPoint Make(std::uint64_t key, float z, float var) { return {key, z, var}; }
  float noise_var() const { return noise_var_m2; }
};
struct CompactKeyedPoint {
  std::uint32_t key;
  float z_m;
  static CompactKeyedPoint Make(std::uint64_t key, float z, float) { return {static_cast<std::uint32_t>(key), z}; }
  float noise_var() const { return 0.0f; }
};

/// Reused buffers (one set per calling thread) so repeated scans do not reallocate.
struct Scratch {
  std::vector<RasterPoint> points;
  std::vector<KeyedPoint> keys, keys_tmp;
  std::vector<CompactKeyedPoint> compact, compact_tmp;
  std::vector<std::uint32_t> run_start;
  std::vector<CellKey> run_keys;
  std::vector<std::int32_t> positions;
  std::vector<size_t> histogram;
};

/// Stable LSD radix sort on the low `bits` bits of the key (11-bit digits), parallel histogram and scatter over
/// contiguous chunks so equal keys keep input order.
template <typename Record>
void RadixSort(std::vector<Record>& a, std::vector<Record>& tmp, int bits, int threads, std::vector<size_t>& hist) {
  constexpr int kDigitBits = 11;
  constexpr size_t kBuckets = size_t{1} << kDigitBits;
  const size_t n = a.size();
  tmp.resize(n);
  hist.assign(kBuckets * static_cast<size_t>(threads), 0);
  for (int shift = 0; shift < bits; shift += kDigitBits) {
    std::fill(hist.begin(), hist.end(), 0);
#pragma omp parallel num_threads(threads)
    {
      const int t = ThreadId();
      const int nt = TeamSize();  // may be below `threads`; chunks follow the real team
      const size_t begin = n * t / nt, end = n * (t + 1) / nt;
      size_t* h = &hist[kBuckets * t];
      for (size_t q = begin; q < end; ++q) ++h[(a[q].key >> shift) & (kBuckets - 1)];
#pragma omp barrier
#pragma omp single
      {
        size_t sum = 0;  // offsets ordered by (digit, thread): stable
        for (size_t d = 0; d < kBuckets; ++d)
          for (int u = 0; u < nt; ++u) {
            const size_t c = hist[kBuckets * u + d];
            hist[kBuckets * u + d] = sum;
            sum += c;
          }
      }
      for (size_t q = begin; q < end; ++q) tmp[h[(a[q].key >> shift) & (kBuckets - 1)]++] = a[q];
    }
    a.swap(tmp);
  }
}

/// Folds one cell's points (in input order) into its state: Welford or 1D Kalman, with Mahalanobis gating.
template <typename Record>
void FuseRun(ElevationCell& cell, const Record* run, size_t count, bool kalman,
             const CloudIntegrationConfig& config, double timestamp_s, size_t& fused, size_t& gated) {
  double mean = cell.mean_m, var = cell.variance_m2;
  double lo = cell.min_m, hi = cell.max_m;
  std::uint32_t n = cell.count, n_gated = cell.gated;
  const double gate2 = config.gate_mahalanobis * config.gate_mahalanobis;
  const double floor2 = config.gate_floor_m * config.gate_floor_m;
  bool fresh = n == 0 && n_gated == 0;
  for (size_t q = 0; q < count; ++q) {
    const Record& p = run[q];
    const double z = p.z_m;
    const double r = kalman ? std::max<double>(p.noise_var(), 1e-12) : 0.0;
    if (fresh) {
      lo = hi = z;
      fresh = false;
    } else {
      lo = std::min(lo, z);
      hi = std::max(hi, z);
    }
    if (n == 0) {
      mean = z;
      var = r;
      n = 1;
      ++fused;
      continue;
    }
    const double innovation = z - mean;
    if (gate2 > 0.0 && n >= static_cast<std::uint32_t>(config.gate_min_count) &&
        innovation * innovation > gate2 * (var + r + floor2)) {
      ++n_gated;
      ++gated;
      continue;
    }
    if (kalman) {  // K = P / (P + R); mean += K (z - mean); P = (1 - K) P
      const double k = var / (var + r);
      mean += k * innovation;
      var = (1.0 - k) * var;
    } else {  // Welford: M2 = n var; M2' = M2 + delta (z - mean')
      const double n1 = n + 1.0;
      mean += innovation / n1;
      var = (var * n + innovation * (z - mean)) / n1;
    }
    ++n;
    ++fused;
  }
  cell.mean_m = static_cast<float>(mean);
  cell.variance_m2 = static_cast<float>(var);
  cell.min_m = static_cast<float>(lo);
  cell.max_m = static_cast<float>(hi);
  cell.count = n;
  cell.gated = n_gated;
  cell.time_s = timestamp_s;
}

/// Keys every rasterised point, sorts, splits the sorted records into per-cell runs, finds or inserts the cells
/// and folds each run into its cell (runs in parallel: each cell is touched by one run only).
template <typename Record>
void SortAndFuse(ElevationMap& map, Scratch& s, std::vector<Record>& keys, std::vector<Record>& keys_tmp,
                 std::int32_t i_min, std::int32_t j_min, int j_bits, int bits, std::uint64_t invalid_key, bool kalman,
                 const CloudIntegrationConfig& config, double timestamp_s, int threads, CloudIntegrationStats& stats) {
  const size_t n = s.points.size();
  const auto nn = static_cast<std::int64_t>(n);
  const std::uint64_t j_mask = (std::uint64_t{1} << j_bits) - 1;
  keys.resize(n);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::int64_t q = 0; q < nn; ++q) {
    const RasterPoint& rp = s.points[q];
    const std::uint64_t key =
        rp.i == std::numeric_limits<std::int32_t>::min()
            ? invalid_key
            : (static_cast<std::uint64_t>(static_cast<std::int64_t>(rp.i) - i_min) << j_bits) |
                  static_cast<std::uint64_t>(static_cast<std::int64_t>(rp.j) - j_min);
    keys[q] = Record::Make(key, rp.z_m, rp.noise_var_m2);
  }
  RadixSort(keys, keys_tmp, bits, threads, s.histogram);

  // Runs of equal keys = cells.
  s.run_start.clear();
  s.run_keys.clear();
  size_t valid_end = n;
  for (size_t q = 0; q < n; ++q) {
    const std::uint64_t key = keys[q].key;
    if (key == invalid_key) {
      valid_end = q;
      break;
    }
    if (q == 0 || key != keys[q - 1].key) {
      s.run_start.push_back(static_cast<std::uint32_t>(q));
      s.run_keys.push_back({static_cast<std::int32_t>(i_min + static_cast<std::int64_t>(key >> j_bits)),
                            static_cast<std::int32_t>(j_min + static_cast<std::int64_t>(key & j_mask))});
    }
  }
  stats.points_dropped = n - valid_end;
  s.run_start.push_back(static_cast<std::uint32_t>(valid_end));
  stats.cells_created = map.FindOrInsertMany(s.run_keys, s.positions, threads);
  stats.cells_touched = s.run_keys.size();

  std::vector<ElevationCell>& cells = map.mutable_cells();
  const auto runs = static_cast<std::int64_t>(s.run_keys.size());
  size_t fused = 0, gated = 0;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 256) reduction(+ : fused, gated)
  for (std::int64_t r = 0; r < runs; ++r) {
    const size_t begin = s.run_start[r], end = s.run_start[r + 1];
    FuseRun(cells[static_cast<size_t>(s.positions[r])], &keys[begin], end - begin, kalman, config,
            timestamp_s, fused, gated);
  }
  stats.points_fused = fused;
  stats.points_gated = gated;
}

void ValidateConfig(const CloudIntegrationConfig& c) {
  Require(std::isfinite(c.noise_a_m) && c.noise_a_m >= 0 && std::isfinite(c.noise_b) && c.noise_b >= 0,
          "CloudIntegrationConfig: noise_a_m and noise_b must be finite and >= 0");
  Require(std::isfinite(c.gate_mahalanobis) && c.gate_mahalanobis >= 0,
          "CloudIntegrationConfig.gate_mahalanobis must be >= 0");
  Require(std::isfinite(c.gate_floor_m) && c.gate_floor_m >= 0, "CloudIntegrationConfig.gate_floor_m must be >= 0");
  Require(c.gate_min_count >= 1, "CloudIntegrationConfig.gate_min_count must be >= 1");
  Require(c.min_range_m >= 0 && c.max_range_m > c.min_range_m, "CloudIntegrationConfig: need 0 <= min_range_m < max_range_m");
}

}  // namespace

CloudIntegrationStats IntegrateCloud(ElevationMap& map, const PointCloud& points_sensor, const Pose& T_world_sensor,
                                     double timestamp_s, const CloudIntegrationConfig& config) {
  ValidateConfig(config);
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
  const bool kalman = config.noise_a_m > 0.0 || config.noise_b > 0.0;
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
  s.points.resize(n);
  std::int32_t i_min = std::numeric_limits<std::int32_t>::max(), i_max = std::numeric_limits<std::int32_t>::min();
  std::int32_t j_min = i_min, j_max = i_max;
  const auto nn = static_cast<std::int64_t>(n);
#pragma omp parallel for num_threads(threads) schedule(static) \
    reduction(min : i_min, j_min) reduction(max : i_max, j_max)
  for (std::int64_t q = 0; q < nn; ++q) {
    const Eigen::Vector3d p = R * points_sensor.points[q] + t;
    const double range = need_range ? (p - sensor_local).norm() : 0.0;
    const double u = p.x() * inv_cell, v = p.y() * inv_cell;
    RasterPoint& rp = s.points[q];
    if (!(std::abs(u) < kLimit && std::abs(v) < kLimit && std::isfinite(p.z()) && range >= config.min_range_m &&
          range <= config.max_range_m)) {  // NaN fails every comparison
      rp.i = std::numeric_limits<std::int32_t>::min();
      continue;
    }
    rp.i = FloorToInt(u);
    rp.j = FloorToInt(v);
    rp.z_m = static_cast<float>(p.z());
    const double sigma = config.noise_a_m + config.noise_b * range;
    rp.noise_var_m2 = static_cast<float>(sigma * sigma);
    i_min = std::min(i_min, rp.i);
    i_max = std::max(i_max, rp.i);
    j_min = std::min(j_min, rp.j);
    j_max = std::max(j_max, rp.j);
  }
  if (i_min > i_max) {
    stats.points_dropped = n;
    return stats;
  }
  // Compact keys over the scan's bounding box: (i - i_min) << j_bits | (j - j_min), i-major, which is also a
  // cache-friendly order for the index tree; decoded with shifts. The invalid key has the top i bit pattern
  // one past i_max, so it sorts after every cell.
  const auto bit_width = [](std::uint64_t range) {
    int b = 1;
    while (b < 63 && (range >> b) != 0) ++b;
    return b;
  };
  const int j_bits = bit_width(static_cast<std::uint64_t>(static_cast<std::int64_t>(j_max) - j_min));
  const std::uint64_t i_span = static_cast<std::uint64_t>(static_cast<std::int64_t>(i_max) - i_min) + 1;
  const int bits = bit_width(i_span) + j_bits;
  const std::uint64_t invalid_key = i_span << j_bits;
  if (!kalman && bits <= 32)
    SortAndFuse(map, s, s.compact, s.compact_tmp, i_min, j_min, j_bits, bits, invalid_key, kalman, config, timestamp_s,
                threads, stats);
  else
    SortAndFuse(map, s, s.keys, s.keys_tmp, i_min, j_min, j_bits, bits, invalid_key, kalman, config, timestamp_s,
                threads, stats);
  return stats;
}

}  // namespace voxfuse
