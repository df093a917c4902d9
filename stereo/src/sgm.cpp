// 8-path semi-global aggregation in 16-bit lanes with SSE2 (8 disparities per instruction). Two raster passes
// (top-down left-to-right, bottom-up right-to-left) of 4 paths each; the passes are independent, so two threads
// run one each. Integer arithmetic: the result does not depend on the thread count.
#include "sgm.hpp"

#include <emmintrin.h>

#include <algorithm>
#include <array>
#include <cstdlib>

namespace voxfuse::stereo::detail {
namespace {

// Guard value of the lanes just outside each pixel's disparities: large enough never to be a minimum, small
// enough that guard + p1 stays in int16.
constexpr std::int16_t kGuard = 0x3FFF;
constexpr int kGuardLanes = 8;
constexpr int kMaxGroups = 1024 / 8;  // num_disparities <= 1024

inline int HorizontalMin(__m128i v) {
  v = _mm_min_epi16(v, _mm_shuffle_epi32(v, 0x4E));
  v = _mm_min_epi16(v, _mm_shuffle_epi32(v, 0xB1));
  v = _mm_min_epi16(v, _mm_srli_epi32(v, 16));
  return static_cast<std::int16_t>(_mm_cvtsi128_si32(v) & 0xFFFF);
}

inline __m128i Costs8(const std::uint8_t* cost) {
  return _mm_unpacklo_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(cost)), _mm_setzero_si128());
}

// First pixel of a path: L = C.
inline int StartPath(const std::uint8_t* cost, std::int16_t* out, int groups, __m128i* acc) {
  __m128i vmin = _mm_set1_epi16(kGuard);
  for (int g = 0; g < groups; ++g) {
    const __m128i l = Costs8(cost + 8 * g);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 8 * g), l);
    vmin = _mm_min_epi16(vmin, l);
    acc[g] = _mm_add_epi16(acc[g], l);
  }
  return HorizontalMin(vmin);
}

// L(p, d) = C(p, d) + min(L(q, d), L(q, d +- 1) + P1, min_k L(q, k) + P2) - min_k L(q, k), q the previous pixel.
inline int PathStep(const std::int16_t* prev, int prev_min, const std::uint8_t* cost, std::int16_t* out, int groups,
                    __m128i p1, int p2, __m128i* acc) {
  const __m128i pm = _mm_set1_epi16(static_cast<std::int16_t>(prev_min));
  const __m128i pm2 = _mm_set1_epi16(static_cast<std::int16_t>(prev_min + p2));
  __m128i vmin = _mm_set1_epi16(kGuard);
  for (int g = 0; g < groups; ++g) {
    const __m128i same = _mm_loadu_si128(reinterpret_cast<const __m128i*>(prev + 8 * g));
    const __m128i below = _mm_loadu_si128(reinterpret_cast<const __m128i*>(prev + 8 * g - 1));
    const __m128i above = _mm_loadu_si128(reinterpret_cast<const __m128i*>(prev + 8 * g + 1));
    __m128i t = _mm_min_epi16(_mm_add_epi16(below, p1), _mm_add_epi16(above, p1));
    t = _mm_min_epi16(_mm_min_epi16(same, t), pm2);
    const __m128i l = _mm_add_epi16(Costs8(cost + 8 * g), _mm_sub_epi16(t, pm));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 8 * g), l);
    vmin = _mm_min_epi16(vmin, l);
    acc[g] = _mm_add_epi16(acc[g], l);
  }
  return HorizontalMin(vmin);
}

// Path costs of one row of pixels for one direction: slot per pixel = guard + stride lanes + guard.
struct PathRow {
  std::vector<std::int16_t> lanes;
  std::vector<int> minimum;
  int slot = 0;
  PathRow(int width, int stride) : lanes(static_cast<size_t>(width) * (stride + 2 * kGuardLanes), kGuard),
                                   minimum(static_cast<size_t>(width)), slot(stride + 2 * kGuardLanes) {}
  std::int16_t* At(int x) { return lanes.data() + static_cast<size_t>(x) * slot + kGuardLanes; }
};

// One raster pass: forward = rows top to bottom, pixels left to right, paths from the left, upper-left, above and
// upper-right; backward = the mirror image. Writes (accumulate = false) or adds to `sums`.
void Pass(const CostVolume& costs, const GreyImage& image, const SgmPenalties& penalties, bool forward,
          bool accumulate, std::int16_t* sums) {
  const int w = costs.width, h = costs.height, stride = costs.stride, groups = stride / 8;
  const int step = forward ? 1 : -1;
  std::array<int, 256> p2_of_step{};
  for (int g = 0; g < 256; ++g) {
    double p2 = penalties.p2;
    if (penalties.p2_gradient_scale > 0) p2 /= 1.0 + g / penalties.p2_gradient_scale;
    p2_of_step[static_cast<size_t>(g)] = std::max(penalties.p1, static_cast<int>(p2 + 0.5));
  }
  auto p2_between = [&](int x0, int y0, int x1, int y1) {
    return p2_of_step[static_cast<size_t>(std::abs(image(x0, y0) - image(x1, y1)))];
  };
  const __m128i p1 = _mm_set1_epi16(static_cast<std::int16_t>(penalties.p1));
  // Row paths (index 0: vertical, 1: diagonal from behind, 2: diagonal from ahead), current and previous row.
  std::vector<PathRow> rows[2];
  for (auto& r : rows)
    for (int k = 0; k < 3; ++k) r.emplace_back(w, stride);
  PathRow horizontal(2, stride);
  __m128i acc[kMaxGroups];
  const int dx[3] = {0, -step, step};

  for (int iy = 0; iy < h; ++iy) {
    const int y = forward ? iy : h - 1 - iy, py = y - step;
    auto& cur = rows[iy & 1];
    auto& prv = rows[(iy & 1) ^ 1];
    int hmin = 0;
    for (int ix = 0; ix < w; ++ix) {
      const int x = forward ? ix : w - 1 - ix;
      const std::uint8_t* cost = costs.At(x, y);
      std::fill(acc, acc + groups, _mm_setzero_si128());
      std::int16_t* hout = horizontal.At(ix & 1);
      if (ix == 0)
        hmin = StartPath(cost, hout, groups, acc);
      else
        hmin = PathStep(horizontal.At((ix - 1) & 1), hmin, cost, hout, groups, p1, p2_between(x, y, x - step, y),
                        acc);
      for (int k = 0; k < 3; ++k) {
        const int px = x + dx[k];
        std::int16_t* out = cur[static_cast<size_t>(k)].At(x);
        int& m = cur[static_cast<size_t>(k)].minimum[static_cast<size_t>(x)];
        if (iy == 0 || px < 0 || px >= w)
          m = StartPath(cost, out, groups, acc);
        else
          m = PathStep(prv[static_cast<size_t>(k)].At(px), prv[static_cast<size_t>(k)].minimum[static_cast<size_t>(px)],
                       cost, out, groups, p1, p2_between(x, y, px, py), acc);
      }
      auto* s = reinterpret_cast<__m128i*>(sums + (static_cast<size_t>(y) * w + x) * stride);
      for (int g = 0; g < groups; ++g)
        _mm_storeu_si128(s + g, accumulate ? _mm_add_epi16(_mm_loadu_si128(s + g), acc[g])
                                           : acc[g]);
    }
  }
}

}  // namespace

AggregatedCosts AggregateSgm(const CostVolume& costs, const GreyImage& left, const SgmPenalties& penalties,
                             int threads, std::int16_t* forward, std::int16_t* backward) {
  AggregatedCosts out;
  out.forward = forward;
  if (threads >= 2) {
    out.backward = backward;
#pragma omp parallel sections num_threads(2)
    {
#pragma omp section
      Pass(costs, left, penalties, true, false, out.forward);
#pragma omp section
      Pass(costs, left, penalties, false, false, out.backward);
    }
  } else {
    Pass(costs, left, penalties, true, false, out.forward);
    Pass(costs, left, penalties, false, true, out.forward);
  }
  return out;
}

}  // namespace voxfuse::stereo::detail
