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

// Path costs of one row of pixels for one direction: slot per pixel = guard + stride lanes + guard.
struct PathRow {
  std::vector<std::int16_t> lanes;
  std::vector<int> minimum;
  int slot = 0;
  PathRow(int width, int stride, std::int16_t fill = kGuard)
      : lanes(static_cast<size_t>(width) * (stride + 2 * kGuardLanes), fill), minimum(static_cast<size_t>(width)),
        slot(stride + 2 * kGuardLanes) {}
  std::int16_t* At(int x) { return lanes.data() + static_cast<size_t>(x) * slot + kGuardLanes; }
};

// One step of the 4 paths of a pass at one pixel, group by group so that the cost load and the path sum stay in
// registers: L_k(p, d) = C(p, d) + min(L_k(q, d), L_k(q, d +- 1) + P1, m_k + P2_k) - m_k, q the previous pixel
// of path k and m_k = min_d L_k(q, d). A path's first pixel reads a zero row (m = 0), which gives L = C.
struct PathStep4 {
  const std::int16_t* prev[4];
  int prev_min[4];
  int p2[4];
  std::int16_t* out[4];
};

inline void Step4(const PathStep4& s, const std::uint8_t* cost, int groups, __m128i p1, std::int16_t* sums,
                  bool accumulate, int* new_min) {
  __m128i pm[4], pm2[4], vmin[4];
  for (int k = 0; k < 4; ++k) {
    pm[k] = _mm_set1_epi16(static_cast<std::int16_t>(s.prev_min[k]));
    pm2[k] = _mm_set1_epi16(static_cast<std::int16_t>(s.prev_min[k] + s.p2[k]));
    vmin[k] = _mm_set1_epi16(kGuard);
  }
  auto* sum = reinterpret_cast<__m128i*>(sums);
  for (int g = 0; g < groups; ++g) {
    const __m128i c = Costs8(cost + 8 * g);
    __m128i acc = accumulate ? _mm_loadu_si128(sum + g) : _mm_setzero_si128();
    for (int k = 0; k < 4; ++k) {
      const std::int16_t* prev = s.prev[k] + 8 * g;
      const __m128i same = _mm_loadu_si128(reinterpret_cast<const __m128i*>(prev));
      const __m128i below = _mm_loadu_si128(reinterpret_cast<const __m128i*>(prev - 1));
      const __m128i above = _mm_loadu_si128(reinterpret_cast<const __m128i*>(prev + 1));
      __m128i t = _mm_add_epi16(_mm_min_epi16(below, above), p1);
      t = _mm_min_epi16(_mm_min_epi16(same, t), pm2[k]);
      const __m128i l = _mm_add_epi16(c, _mm_sub_epi16(t, pm[k]));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(s.out[k] + 8 * g), l);
      vmin[k] = _mm_min_epi16(vmin[k], l);
      acc = _mm_add_epi16(acc, l);
    }
    _mm_storeu_si128(sum + g, acc);
  }
  for (int k = 0; k < 4; ++k) new_min[k] = HorizontalMin(vmin[k]);
}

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
  // Row paths (index 0: vertical, 1: diagonal from behind, 2: diagonal from ahead), current and previous row;
  // slot 3 of a row holds the horizontal path (two pixels, alternating).
  std::vector<PathRow> rows[2];
  for (auto& r : rows)
    for (int k = 0; k < 3; ++k) r.emplace_back(w, stride);
  PathRow horizontal(2, stride);
  PathRow zero(1, stride, 0);  // the "previous pixel" of a path's first pixel
  std::fill(zero.At(0) - kGuardLanes, zero.At(0), kGuard);
  std::fill(zero.At(0) + stride, zero.At(0) + stride + kGuardLanes, kGuard);
  const int dx[3] = {0, -step, step};
  PathStep4 s{};
  int new_min[4];

  for (int iy = 0; iy < h; ++iy) {
    const int y = forward ? iy : h - 1 - iy, py = y - step;
    auto& cur = rows[iy & 1];
    auto& prv = rows[(iy & 1) ^ 1];
    int hmin = 0;
    for (int ix = 0; ix < w; ++ix) {
      const int x = forward ? ix : w - 1 - ix;
      for (int k = 0; k < 3; ++k) {
        const int px = x + dx[k];
        s.out[k] = cur[static_cast<size_t>(k)].At(x);
        if (iy == 0 || px < 0 || px >= w) {
          s.prev[k] = zero.At(0), s.prev_min[k] = 0, s.p2[k] = 0;
        } else {
          s.prev[k] = prv[static_cast<size_t>(k)].At(px);
          s.prev_min[k] = prv[static_cast<size_t>(k)].minimum[static_cast<size_t>(px)];
          s.p2[k] = p2_between(x, y, px, py);
        }
      }
      s.out[3] = horizontal.At(ix & 1);
      if (ix == 0) {
        s.prev[3] = zero.At(0), s.prev_min[3] = 0, s.p2[3] = 0;
      } else {
        s.prev[3] = horizontal.At((ix - 1) & 1), s.prev_min[3] = hmin, s.p2[3] = p2_between(x, y, x - step, y);
      }
      Step4(s, costs.At(x, y), groups, p1, sums + (static_cast<size_t>(y) * w + x) * stride, accumulate, new_min);
      for (int k = 0; k < 3; ++k) cur[static_cast<size_t>(k)].minimum[static_cast<size_t>(x)] = new_min[k];
      hmin = new_min[3];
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
