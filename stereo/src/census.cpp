// Census costs with SSE2 (the x86-64 baseline): the Hamming distance of two 64-bit signatures is a byte-wise
// SWAR popcount summed by psadbw, two disparities per vector.
#include "census.hpp"

#include <emmintrin.h>

#include <algorithm>

namespace voxfuse::stereo::detail {

std::vector<std::uint64_t> CensusTransform(const GreyImage& image, int threads) {
  const int w = image.width, h = image.height;
  constexpr int rx = kCensusWidth / 2, ry = kCensusHeight / 2;
  // Border-replicated copy, rows padded so 16 pixels can always be loaded at every window offset.
  const int blocks = (w + 15) / 16, pw = blocks * 16 + 2 * rx, ph = h + 2 * ry;
  std::vector<std::uint8_t> padded(static_cast<size_t>(pw) * ph);
  for (int y = 0; y < ph; ++y) {
    const std::uint8_t* src = &image.data[static_cast<size_t>(std::clamp(y - ry, 0, h - 1)) * w];
    std::uint8_t* dst = &padded[static_cast<size_t>(y) * pw];
    for (int x = 0; x < pw; ++x) dst[x] = src[std::clamp(x - rx, 0, w - 1)];
  }
  std::vector<std::uint64_t> census(static_cast<size_t>(w) * h);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* top = &padded[static_cast<size_t>(y) * pw];
    const __m128i flip = _mm_set1_epi8(static_cast<char>(0x80)), one = _mm_set1_epi8(1);
    for (int b = 0; b < blocks; ++b) {
      const int x0 = b * 16;
      // Unsigned a < c as signed compare of the sign-flipped bytes.
      const __m128i centre = _mm_xor_si128(
          _mm_loadu_si128(reinterpret_cast<const __m128i*>(top + static_cast<size_t>(ry) * pw + x0 + rx)), flip);
      // Byte k of pixel p collects the comparisons of neighbours 8k .. 8k+7 (bit order is irrelevant to the
      // Hamming distance as long as both images use the same).
      __m128i bytes[8];
      for (auto& v : bytes) v = _mm_setzero_si128();
      int bit = 0;
      for (int j = 0; j < kCensusHeight; ++j)
        for (int i = 0; i < kCensusWidth; ++i) {
          if (j == ry && i == rx) continue;
          const __m128i p = _mm_xor_si128(
              _mm_loadu_si128(reinterpret_cast<const __m128i*>(top + static_cast<size_t>(j) * pw + x0 + i)), flip);
          __m128i& acc = bytes[bit >> 3];
          acc = _mm_or_si128(_mm_add_epi8(acc, acc), _mm_and_si128(_mm_cmplt_epi8(p, centre), one));
          ++bit;
        }
      // Transpose 8 x 16 bytes into 16 little-endian 64-bit signatures.
      const __m128i a0 = _mm_unpacklo_epi8(bytes[0], bytes[1]), a1 = _mm_unpackhi_epi8(bytes[0], bytes[1]);
      const __m128i a2 = _mm_unpacklo_epi8(bytes[2], bytes[3]), a3 = _mm_unpackhi_epi8(bytes[2], bytes[3]);
      const __m128i a4 = _mm_unpacklo_epi8(bytes[4], bytes[5]), a5 = _mm_unpackhi_epi8(bytes[4], bytes[5]);
      const __m128i a6 = _mm_unpacklo_epi8(bytes[6], bytes[7]), a7 = _mm_unpackhi_epi8(bytes[6], bytes[7]);
      const __m128i b0 = _mm_unpacklo_epi16(a0, a2), b1 = _mm_unpackhi_epi16(a0, a2);
      const __m128i b2 = _mm_unpacklo_epi16(a1, a3), b3 = _mm_unpackhi_epi16(a1, a3);
      const __m128i b4 = _mm_unpacklo_epi16(a4, a6), b5 = _mm_unpackhi_epi16(a4, a6);
      const __m128i b6 = _mm_unpacklo_epi16(a5, a7), b7 = _mm_unpackhi_epi16(a5, a7);
      alignas(16) std::uint64_t out[16];
      auto* o = reinterpret_cast<__m128i*>(out);
      o[0] = _mm_unpacklo_epi32(b0, b4);
      o[1] = _mm_unpackhi_epi32(b0, b4);
      o[2] = _mm_unpacklo_epi32(b1, b5);
      o[3] = _mm_unpackhi_epi32(b1, b5);
      o[4] = _mm_unpacklo_epi32(b2, b6);
      o[5] = _mm_unpackhi_epi32(b2, b6);
      o[6] = _mm_unpacklo_epi32(b3, b7);
      o[7] = _mm_unpackhi_epi32(b3, b7);
      const int count = std::min(16, w - x0);
      std::copy(out, out + count, &census[static_cast<size_t>(y) * w + x0]);
    }
  }
  return census;
}

namespace {

inline int Popcount64(std::uint64_t v) {
  v = v - ((v >> 1) & 0x5555555555555555ull);
  v = (v & 0x3333333333333333ull) + ((v >> 2) & 0x3333333333333333ull);
  v = (v + (v >> 4)) & 0x0f0f0f0f0f0f0f0full;
  return static_cast<int>((v * 0x0101010101010101ull) >> 56);
}

// Popcounts of the two 64-bit lanes of a ^ b, in 16-bit lanes 0 and 4.
inline __m128i Hamming2(__m128i a, __m128i b) {
  const __m128i m1 = _mm_set1_epi8(0x55), m2 = _mm_set1_epi8(0x33), m4 = _mm_set1_epi8(0x0f);
  __m128i v = _mm_xor_si128(a, b);
  v = _mm_sub_epi8(v, _mm_and_si128(_mm_srli_epi64(v, 1), m1));
  v = _mm_add_epi8(_mm_and_si128(v, m2), _mm_and_si128(_mm_srli_epi64(v, 2), m2));
  v = _mm_and_si128(_mm_add_epi8(v, _mm_srli_epi64(v, 4)), m4);
  return _mm_sad_epu8(v, _mm_setzero_si128());
}

// One pixel's costs with the POPCNT instruction (every x86-64 CPU since 2008; checked at run time, the build's
// baseline is SSE2): one instruction per disparity against 7 for the SSE2 byte-wise count, same integers.
__attribute__((target("popcnt"))) void PixelCostsPopcnt(std::uint64_t l, const std::uint64_t* r, int x, int n,
                                                        std::uint8_t* out) {
  int d = 0;
  for (const int last = x < n - 1 ? x : n - 1; d <= last; ++d)
    out[d] = static_cast<std::uint8_t>(__builtin_popcountll(l ^ r[x - d]));
  for (; d < n; ++d) out[d] = static_cast<std::uint8_t>(__builtin_popcountll(l ^ r[0]));
}

bool HavePopcnt() {
  static const bool have = __builtin_cpu_supports("popcnt");
  return have;
}

}  // namespace

std::size_t CostCells(int width, int height, int num_disparities) {
  return static_cast<std::size_t>(width) * static_cast<std::size_t>(height) *
         static_cast<std::size_t>((num_disparities + 15) / 16 * 16);
}

CostVolume CensusCostVolume(const GreyImage& left, const GreyImage& right, int num_disparities, int threads,
                            std::uint8_t* storage) {
  CostVolume volume;
  volume.width = left.width;
  volume.height = left.height;
  volume.num_disparities = num_disparities;
  volume.stride = (num_disparities + 15) / 16 * 16;
  const int w = volume.width, h = volume.height, stride = volume.stride, n = num_disparities;
  volume.cost = storage;
  const std::vector<std::uint64_t> cl = CensusTransform(left, threads), cr = CensusTransform(right, threads);
  const bool popcnt = HavePopcnt();
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int y = 0; y < h; ++y) {
    const std::uint64_t* l = &cl[static_cast<size_t>(y) * w];
    const std::uint64_t* r = &cr[static_cast<size_t>(y) * w];
    for (int x = 0; x < w; ++x) {
      std::uint8_t* out = volume.cost + (static_cast<size_t>(y) * w + x) * stride;
      int d = 0;
      if (popcnt) {
        PixelCostsPopcnt(l[x], r, x, n, out);
      } else if (x >= stride) {
        // 16 disparities per step: right signatures x-d-1, x-d are loaded as one pair (lane 0 = disparity d+1).
        const __m128i a = _mm_set1_epi64x(static_cast<long long>(l[x]));
        for (; d < stride; d += 16) {
          __m128i s[8];
          for (int k = 0; k < 8; ++k)
            s[k] = Hamming2(a, _mm_loadu_si128(reinterpret_cast<const __m128i*>(r + x - d - 2 * k - 1)));
          // 64-bit counts -> 16-bit lanes in disparity order (pairs come swapped: fix with shuffles).
          const __m128i q0 = _mm_packs_epi32(_mm_packs_epi32(s[0], s[1]), _mm_packs_epi32(s[2], s[3]));
          const __m128i q1 = _mm_packs_epi32(_mm_packs_epi32(s[4], s[5]), _mm_packs_epi32(s[6], s[7]));
          const __m128i f0 = _mm_shufflehi_epi16(_mm_shufflelo_epi16(q0, 0xB1), 0xB1);
          const __m128i f1 = _mm_shufflehi_epi16(_mm_shufflelo_epi16(q1, 0xB1), 0xB1);
          _mm_storeu_si128(reinterpret_cast<__m128i*>(out + d), _mm_packus_epi16(f0, f1));
        }
      } else {
        for (; d < n; ++d) out[d] = static_cast<std::uint8_t>(Popcount64(l[x] ^ r[std::max(x - d, 0)]));
      }
      for (d = n; d < stride; ++d) out[d] = kPaddingCost;
    }
  }
  return volume;
}

}  // namespace voxfuse::stereo::detail
