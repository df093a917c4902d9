#include "refine.hpp"

#include <emmintrin.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <vector>

namespace voxfuse::stereo::detail {

namespace {

constexpr std::int16_t kNoCost = std::numeric_limits<std::int16_t>::max();

inline int HorizontalMin(__m128i v) {
  v = _mm_min_epi16(v, _mm_shuffle_epi32(v, 0x4E));
  v = _mm_min_epi16(v, _mm_shuffle_epi32(v, 0xB1));
  v = _mm_min_epi16(v, _mm_srli_epi32(v, 16));
  return static_cast<std::int16_t>(_mm_cvtsi128_si32(v) & 0xFFFF);
}

inline __m128i Reverse8(__m128i v) {
  v = _mm_shuffle_epi32(v, 0x1B);
  return _mm_shufflehi_epi16(_mm_shufflelo_epi16(v, 0xB1), 0xB1);
}

// Lowest cost over the 8-lane groups of one pixel (padding lanes hold costs above every real one).
inline int MinCost(const std::int16_t* s, int groups) {
  __m128i m = _mm_set1_epi16(kNoCost);
  for (int g = 0; g < groups; ++g) m = _mm_min_epi16(m, _mm_loadu_si128(reinterpret_cast<const __m128i*>(s + 8 * g)));
  return HorizontalMin(m);
}

// Smallest disparity whose cost equals `cost`.
inline int FirstAt(const std::int16_t* s, int groups, int cost) {
  const __m128i c = _mm_set1_epi16(static_cast<std::int16_t>(cost));
  for (int g = 0; g < groups; ++g) {
    const int mask =
        _mm_movemask_epi8(_mm_cmpeq_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(s + 8 * g)), c));
    if (mask) return 8 * g + __builtin_ctz(static_cast<unsigned>(mask)) / 2;
  }
  return 0;  // unreachable: `cost` is one of the values
}

}  // namespace

Selection SelectDisparities(const AggregatedCosts& sums, const CostVolume& volume, const DisparityConfig& config,
                            int threads) {
  const int w = volume.width, h = volume.height, stride = volume.stride, n = volume.num_disparities;
  Selection out;
  out.disparity = DisparityImage(w, h, 0.f);
  out.confidence = Image<float>(w, h, 0.f);
  out.state = Image<std::uint8_t>(w, h, kStateNone);
  const bool split = sums.backward != nullptr;
  const int uniqueness = config.uniqueness_percent;

#pragma omp parallel num_threads(threads)
  {
    // One pixel's summed costs at a time (at most 2 KB: stays in L1, where a row would not).
    std::vector<std::int16_t> summed(static_cast<size_t>(stride));
    std::vector<int> best_of(static_cast<size_t>(w)), right_best(static_cast<size_t>(w));
    std::vector<std::uint8_t> pointed(static_cast<size_t>(w));
    // The right image's running winners, at index xr + stride (so x - d never goes below 0).
    std::vector<std::int16_t> right_cost(static_cast<size_t>(w + stride)), right_disp(right_cost.size());
    const int groups = stride / 8;
    const __m128i lanes_down = _mm_setr_epi16(7, 6, 5, 4, 3, 2, 1, 0);
#pragma omp for schedule(static)
    for (int y = 0; y < h; ++y) {
      const size_t base = static_cast<size_t>(y) * w * stride;
      const std::int16_t* forward = sums.forward + base;
      const std::int16_t* other = split ? sums.backward + base : nullptr;
      std::fill(right_cost.begin(), right_cost.end(), kNoCost);
      std::fill(right_disp.begin(), right_disp.end(), std::int16_t{-1});
      for (int x = 0; x < w; ++x) {
        std::int16_t* s = summed.data();
        const auto* f = reinterpret_cast<const __m128i*>(forward + static_cast<size_t>(x) * stride);
        if (split) {
          const auto* o = reinterpret_cast<const __m128i*>(other + static_cast<size_t>(x) * stride);
          for (int g = 0; g < groups; ++g)
            _mm_storeu_si128(reinterpret_cast<__m128i*>(s + 8 * g),
                             _mm_add_epi16(_mm_loadu_si128(f + g), _mm_loadu_si128(o + g)));
        } else {
          for (int g = 0; g < groups; ++g)
            _mm_storeu_si128(reinterpret_cast<__m128i*>(s + 8 * g), _mm_loadu_si128(f + g));
        }
        // Right image's winner at xr = x - d from the same costs: lanes reversed so that xr ascends; strict <
        // keeps the smallest disparity on ties (candidates of one xr arrive in ascending d).
        for (int g = 0; g < groups; ++g) {
          const size_t at = static_cast<size_t>(x - 8 * g - 7 + stride);
          auto* rc = reinterpret_cast<__m128i*>(&right_cost[at]);
          auto* rd = reinterpret_cast<__m128i*>(&right_disp[at]);
          const __m128i cost = Reverse8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(s + 8 * g)));
          const __m128i old_cost = _mm_loadu_si128(rc), old_disp = _mm_loadu_si128(rd);
          const __m128i better = _mm_cmplt_epi16(cost, old_cost);
          const __m128i disp = _mm_add_epi16(lanes_down, _mm_set1_epi16(static_cast<std::int16_t>(8 * g)));
          _mm_storeu_si128(rc, _mm_min_epi16(cost, old_cost));
          _mm_storeu_si128(rd, _mm_or_si128(_mm_and_si128(better, disp), _mm_andnot_si128(better, old_disp)));
        }
        const int best_cost = MinCost(s, groups);
        const int best = FirstAt(s, groups, best_cost);
        best_of[static_cast<size_t>(x)] = best;
        const int a = best > 0 ? s[best - 1] : kNoCost, b = best + 1 < n ? s[best + 1] : kNoCost;
        // Second best beyond +-1 px: mask the winner's neighbourhood in the scratch row (padding lanes hold
        // costs above every real one, so they never count).
        for (int d = std::max(best - 1, 0); d <= std::min(best + 1, n - 1); ++d) s[d] = kNoCost;
        const int second = n > 3 ? MinCost(s, groups) : kNoCost;
        const bool has_second = second != kNoCost;
        // OpenCV's uniqueness test: reject when some cost beyond +-1 is within uniqueness % of the best.
        if (has_second && second * (100 - uniqueness) < best_cost * 100) {
          best_of[static_cast<size_t>(x)] = -1;
          continue;
        }
        float d = static_cast<float>(best);
        if (config.subpixel && best > 0 && best < n - 1) {
          // Equiangular (V-shaped) fit: census costs grow about linearly with the shift, where a parabola is
          // biased toward whole pixels (0.17 px at quarter-pixel shifts against 0.12 px; bench/stereo/RESULTS.md).
          const int denom = std::max(a, b) - best_cost;
          if (denom > 0) d += static_cast<float>(a - b) / (2.0f * static_cast<float>(denom));
        }
        out.disparity(x, y) = d;
        out.confidence(x, y) =
            has_second && second > 0 ? static_cast<float>(second - best_cost) / static_cast<float>(second) : 1.f;
        out.state(x, y) = kStateMatched;
      }
      // pointed[x]: some right pixel's winner points back at left pixel x (xr + d = x).
      std::fill(pointed.begin(), pointed.end(), std::uint8_t{0});
      for (int xr = 0; xr < w; ++xr) {
        const int d = right_disp[static_cast<size_t>(xr + stride)];
        right_best[static_cast<size_t>(xr)] = d;
        if (d >= 0 && xr + d < w) pointed[static_cast<size_t>(xr + d)] = 1;
      }
      for (int x = 0; x < w; ++x) {
        const int best = best_of[static_cast<size_t>(x)];
        if (best < 0) continue;
        bool consistent = true;
        if (config.lr_max_diff >= 0) {
          const int xr = x - best;
          consistent = xr >= 0 && std::abs(right_best[static_cast<size_t>(xr)] - best) <= config.lr_max_diff;
        }
        if (consistent && out.disparity(x, y) > 0.f) continue;
        out.disparity(x, y) = 0.f;
        out.confidence(x, y) = 0.f;
        // Occluded when no right pixel's winner points back at x (Hirschmueller 2008, section 3.4).
        out.state(x, y) = pointed[static_cast<size_t>(x)] ? kStateNone : kStateOccluded;
      }
    }
  }
  return out;
}

}  // namespace voxfuse::stereo::detail
