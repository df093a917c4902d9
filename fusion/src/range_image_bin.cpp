// Internal: binning an unorganised lidar scan into a spherical range image, with its layout (rings and azimuth
// resolution) estimated from the scan itself.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>

#include "range_image.hpp"

namespace voxfuse::fusion_detail {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kHistStep = 0.02 * kDeg;        // elevation histogram cell
constexpr int kAzCells = 1 << 15;                 // azimuth occupancy cells per revolution (0.011 deg)
constexpr double kDefaultStep = 0.2 * kDeg;       // bin size for scans too sparse to measure
constexpr size_t kMaxBins = size_t{1} << 23;      // range-image size cap (32 MiB of float)

struct Angles {
  std::vector<float> el, az;
};

/// Row bounds from sorted ring centres/edges: boundaries halfway between neighbouring rings' edges, the outer
/// rows extended by half the neighbouring gap (or by `pad` for a single ring).
void RowsFromRings(const std::vector<double>& lo, const std::vector<double>& hi, double pad, SphericalImage& img) {
  const size_t n = lo.size();
  img.row_el_lo.assign(n, 0.0f), img.row_el_hi.assign(n, 0.0f);
  for (size_t i = 0; i < n; ++i) {
    const double below = i > 0 ? 0.5 * (hi[i - 1] + lo[i]) : lo[i] - (n > 1 ? 0.5 * (lo[1] - hi[0]) : pad);
    const double above = i + 1 < n ? 0.5 * (hi[i] + lo[i + 1]) : hi[i] + (n > 1 ? 0.5 * (lo[i] - hi[i - 1]) : pad);
    img.row_el_lo[i] = static_cast<float>(std::max(below, -0.5 * kPi));
    img.row_el_hi[i] = static_cast<float>(std::min(above, 0.5 * kPi));
  }
}

/// Rings from the elevation histogram: runs of occupied cells, ignoring stray cells. False when the scan has no
/// clear ring structure (runs as wide as the gaps between them).
bool DetectRings(const Angles& a, const std::vector<std::uint8_t>& valid, int threads, std::vector<double>& lo,
                 std::vector<double>& hi) {
  const int cells = static_cast<int>(std::ceil(kPi / kHistStep)) + 1;
  // Counts and sums of elevation in integer units of 1e-8 rad per cell: exact, so thread-count independent.
  std::vector<std::vector<std::uint32_t>> local(static_cast<size_t>(threads), std::vector<std::uint32_t>(cells, 0));
  std::vector<std::vector<std::int64_t>> local_sum(static_cast<size_t>(threads), std::vector<std::int64_t>(cells, 0));
  const long long n = static_cast<long long>(a.el.size());
#pragma omp parallel num_threads(threads)
  {
    auto& h = local[static_cast<size_t>(omp_get_thread_num())];
    auto& sum = local_sum[static_cast<size_t>(omp_get_thread_num())];
#pragma omp for schedule(static)
    for (long long i = 0; i < n; ++i) {
      if (!valid[i]) continue;
      const int c = std::clamp(static_cast<int>((a.el[i] + 0.5 * kPi) / kHistStep), 0, cells - 1);
      h[c]++;
      sum[c] += static_cast<std::int64_t>(std::llround(a.el[i] * 1e8));
    }
  }
  std::vector<std::uint32_t> hist(cells, 0);
  std::vector<std::int64_t> el_sum(cells, 0);
  for (int t = 0; t < threads; ++t)
    for (int c = 0; c < cells; ++c) hist[c] += local[t][c], el_sum[c] += local_sum[t][c];
  struct Run {
    int a, b;
    std::uint64_t count;
    std::int64_t sum;
  };
  std::vector<Run> runs;
  for (int c = 0; c < cells;) {
    if (!hist[c]) {
      ++c;
      continue;
    }
    Run r{c, c, 0, 0};
    while (c < cells && hist[c]) r.count += hist[c], r.sum += el_sum[c], r.b = c++;
    runs.push_back(r);
  }
  if (runs.empty() || runs.size() > 2048) return false;
  std::vector<std::uint64_t> counts;
  for (const Run& r : runs) counts.push_back(r.count);
  std::nth_element(counts.begin(), counts.begin() + counts.size() / 2, counts.end());
  const std::uint64_t min_count = std::max<std::uint64_t>(2, counts[counts.size() / 2] / 50);
  std::vector<Run> rings;
  for (const Run& r : runs)
    if (r.count >= min_count || runs.size() == 1) rings.push_back(r);
  if (rings.empty() || rings.size() > 1024) return false;
  // Ring structure: every ring narrower than the gaps on both sides.
  for (size_t i = 0; i < rings.size(); ++i) {
    const int width = rings[i].b - rings[i].a + 1;
    if (i > 0 && rings[i].a - rings[i - 1].b - 1 < width) return false;
    if (i + 1 < rings.size() && rings[i + 1].a - rings[i].b - 1 < width) return false;
  }
  // Each ring at its mean elevation; rows then split halfway between neighbouring rings.
  lo.clear(), hi.clear();
  for (const Run& r : rings) lo.push_back(static_cast<double>(r.sum) / static_cast<double>(r.count) * 1e-8);
  hi = lo;
  return true;
}

/// Row of each valid point (-1 = none), from the elevation lookup table.
std::vector<int> PointRows(const SphericalImage& img, const Angles& a, const std::vector<std::uint8_t>& valid,
                           int threads) {
  std::vector<int> rows(a.el.size(), -1);
  const long long n = static_cast<long long>(a.el.size());
#pragma omp parallel for num_threads(threads) schedule(static)
  for (long long i = 0; i < n; ++i) {
    if (!valid[i]) continue;
    const float fe = (a.el[i] - img.lut_el0) * img.lut_inv_step;
    if (fe >= 0.0f && fe < static_cast<float>(img.lut.size())) rows[i] = img.lut[static_cast<size_t>(fe)];
  }
  return rows;
}

/// Typical azimuth step between neighbouring returns of one row [rad], 0 when too few neighbours.
double EstimateAzimuthStep(int num_rows, const Angles& a, const std::vector<int>& rows) {
  constexpr int kWords = kAzCells / 64;
  std::vector<std::uint64_t> bits(static_cast<size_t>(num_rows) * kWords, 0);
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i] < 0) continue;
    const int cell = std::clamp(static_cast<int>((a.az[i] + kPi) / (2.0 * kPi) * kAzCells), 0, kAzCells - 1);
    bits[static_cast<size_t>(rows[i]) * kWords + cell / 64] |= std::uint64_t{1} << (cell % 64);
  }
  constexpr int kMaxGap = 2048;
  std::vector<std::uint64_t> gaps(kMaxGap, 0);
  std::uint64_t total = 0;
  for (int r = 0; r < num_rows; ++r) {
    int prev = -1;
    for (int w = 0; w < kWords; ++w) {
      std::uint64_t word = bits[static_cast<size_t>(r) * kWords + w];
      while (word) {
        const int cell = w * 64 + __builtin_ctzll(word);
        word &= word - 1;
        if (prev >= 0 && cell - prev < kMaxGap) ++gaps[cell - prev], ++total;
        prev = cell;
      }
    }
  }
  if (total < 16) return 0.0;
  std::uint64_t seen = 0;
  int median = 1;
  for (; median < kMaxGap; ++median)
    if ((seen += gaps[median]) * 2 >= total) break;
  // Mean over gaps near the median: sub-cell precision of the step.
  double sum = 0.0, cnt = 0.0;
  for (int g = std::max(1, median / 2); g <= std::min(kMaxGap - 1, median * 3 / 2); ++g)
    sum += static_cast<double>(g) * gaps[g], cnt += static_cast<double>(gaps[g]);
  return sum / cnt * 2.0 * kPi / kAzCells;
}

/// Bin size for a scan without rings: the mean angular spacing, sqrt(covered solid angle / returns), from the
/// occupancy of 1-degree cells.
double UniformStep(const Angles& a, const std::vector<std::uint8_t>& valid) {
  std::vector<std::uint8_t> occ(180 * 360, 0);
  double area = 0.0;
  size_t count = 0;
  for (size_t i = 0; i < a.el.size(); ++i) {
    if (!valid[i]) continue;
    ++count;
    const int e = std::clamp(static_cast<int>((a.el[i] + 0.5 * kPi) / kDeg), 0, 179);
    const int z = std::clamp(static_cast<int>((a.az[i] + kPi) / kDeg), 0, 359);
    if (!occ[e * 360 + z]) occ[e * 360 + z] = 1, area += std::cos((e + 0.5) * kDeg - 0.5 * kPi) * kDeg * kDeg;
  }
  if (count < 16) return 0.0;
  return std::clamp(std::sqrt(area / static_cast<double>(count)), 0.02 * kDeg, 2.0 * kDeg);
}

/// Azimuth of column 0 per row: the circular mean phase of the row's first returns (in point order).
void RowPhases(const Angles& a, const std::vector<int>& rows, SphericalImage& img) {
  constexpr int kSamples = 256;
  std::vector<double> c(img.rows, 0.0), s(img.rows, 0.0);
  std::vector<int> n(img.rows, 0);
  for (size_t i = 0; i < rows.size(); ++i) {
    const int r = rows[i];
    if (r < 0 || n[r] >= kSamples) continue;
    const double phase = 2.0 * kPi * a.az[i] / img.az_step;
    c[r] += std::cos(phase), s[r] += std::sin(phase), ++n[r];
  }
  img.row_az0.assign(img.rows, 0.0f);
  for (int r = 0; r < img.rows; ++r)
    if (n[r] > 0) img.row_az0[r] = static_cast<float>(std::atan2(s[r], c[r]) / (2.0 * kPi) * img.az_step);
}

}  // namespace

SphericalImage BinScan(const std::vector<Eigen::Vector3d>& points_sensor, const std::vector<std::uint8_t>& valid,
                       const std::vector<double>& beam_elevations_rad, double az_step_rad,
                       const std::vector<Eigen::Vector3f>* colors, int threads) {
  const long long n = static_cast<long long>(points_sensor.size());
  Angles a;
  a.el.assign(points_sensor.size(), 0.0f), a.az.assign(points_sensor.size(), 0.0f);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (long long i = 0; i < n; ++i) {
    if (!valid[i]) continue;
    const Eigen::Vector3f p = points_sensor[i].cast<float>();
    a.el[i] = FastAtan2(p.z(), std::sqrt(p.x() * p.x() + p.y() * p.y()));
    a.az[i] = FastAtan2(p.y(), p.x());
  }

  SphericalImage img;
  // Rows: the given beams, the scan's rings, or (no rings) uniform rows at the azimuth resolution.
  std::vector<double> lo, hi;
  bool uniform = false;
  const double pad = 0.5 * (az_step_rad > 0.0 ? az_step_rad : kDefaultStep);
  if (!beam_elevations_rad.empty()) {
    lo = beam_elevations_rad;
    std::sort(lo.begin(), lo.end());
    hi = lo;
  } else if (!DetectRings(a, valid, threads, lo, hi)) {
    uniform = true;
    lo = {-0.5 * kPi}, hi = {0.5 * kPi};  // provisional single row to measure the azimuth step
  }
  RowsFromRings(lo, hi, pad, img);
  img.rows = static_cast<int>(img.row_el_lo.size());
  img.BuildLut();
  std::vector<int> rows;
  double step = az_step_rad;
  if (!uniform) {
    rows = PointRows(img, a, valid, threads);
    if (!(step > 0.0)) step = EstimateAzimuthStep(img.rows, a, rows);
  } else if (!(step > 0.0)) {
    step = UniformStep(a, valid);
  }
  if (!(step > 0.0)) step = kDefaultStep;
  if (uniform) {
    float el_min = 0.5f * static_cast<float>(kPi), el_max = -el_min;
    for (long long i = 0; i < n; ++i)
      if (valid[i]) el_min = std::min(el_min, a.el[i]), el_max = std::max(el_max, a.el[i]);
    if (!(el_min <= el_max)) el_min = el_max = 0.0f;
    const int count = std::clamp(static_cast<int>(std::ceil((el_max - el_min) / step)) + 1, 1, 4096);
    const double h = std::max(step, static_cast<double>(el_max - el_min) / std::max(1, count - 1));
    img.row_el_lo.clear(), img.row_el_hi.clear();
    for (int r = 0; r < count; ++r) {
      const double l = std::max(-0.5 * kPi, el_min - 0.5 * h + r * h);
      img.row_el_lo.push_back(static_cast<float>(l));
      img.row_el_hi.push_back(static_cast<float>(std::min(0.5 * kPi, el_min - 0.5 * h + (r + 1) * h)));
    }
    img.rows = count;
    img.BuildLut();
    rows = PointRows(img, a, valid, threads);
  }
  img.cols = std::max(1, static_cast<int>(std::lround(2.0 * kPi / step)));
  while (static_cast<size_t>(img.cols) * img.rows > kMaxBins) img.cols = std::max(1, img.cols / 2);
  img.az_step = static_cast<float>(2.0 * kPi / img.cols);
  img.inv_az_step = 1.0f / img.az_step;
  img.full_circle = true;
  RowPhases(a, rows, img);

  // Nearest return per bin: atomic minimum of (range bits, point index), independent of thread order.
  const size_t bins = static_cast<size_t>(img.rows) * img.cols;
  std::vector<std::atomic<std::uint64_t>> best(bins);
  for (auto& b : best) b.store(~std::uint64_t{0}, std::memory_order_relaxed);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (long long i = 0; i < n; ++i) {
    if (rows[i] < 0) continue;
    const Eigen::Vector3f p = points_sensor[i].cast<float>();
    const long long bin = img.Bin(p.x(), p.y(), p.z());
    if (bin < 0) continue;
    const float r = static_cast<float>(points_sensor[i].norm());
    std::uint32_t bits;
    std::memcpy(&bits, &r, sizeof bits);
    const std::uint64_t key = (static_cast<std::uint64_t>(bits) << 32) | static_cast<std::uint64_t>(i);
    auto& slot = best[static_cast<size_t>(bin)];
    std::uint64_t cur = slot.load(std::memory_order_relaxed);
    while (key < cur && !slot.compare_exchange_weak(cur, key, std::memory_order_relaxed)) {
    }
  }
  img.range.assign(bins, 0.0f);
  if (colors) img.rgb.assign(bins, Eigen::Vector3f::Zero());
  float max_range = 0.0f;
  for (size_t b = 0; b < bins; ++b) {
    const std::uint64_t key = best[b].load(std::memory_order_relaxed);
    if (key == ~std::uint64_t{0}) continue;
    const auto bits = static_cast<std::uint32_t>(key >> 32);
    std::memcpy(&img.range[b], &bits, sizeof bits);
    max_range = std::max(max_range, img.range[b]);
    if (colors) img.rgb[b] = (*colors)[key & 0xffffffffu];
  }
  img.max_range = max_range;
  return img;
}

}  // namespace voxfuse::fusion_detail
