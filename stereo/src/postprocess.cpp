#include "refine.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace voxfuse::stereo::detail {

void RemoveSpeckles(DisparityImage& disparity, Image<std::uint8_t>& state, int max_size, double range) {
  if (max_size <= 0) return;
  const int w = disparity.width, h = disparity.height;
  std::vector<int> label(static_cast<size_t>(w) * h, 0), stack, members;
  int next_label = 0;
  for (int start = 0; start < w * h; ++start) {
    if (state.data[static_cast<size_t>(start)] != kStateMatched || label[static_cast<size_t>(start)]) continue;
    // Flood fill one region; deterministic (fixed scan and neighbour order).
    ++next_label;
    members.clear();
    stack.assign(1, start);
    label[static_cast<size_t>(start)] = next_label;
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      members.push_back(p);
      const int x = p % w, y = p / w;
      const float d = disparity.data[static_cast<size_t>(p)];
      const int neighbours[4] = {x > 0 ? p - 1 : -1, x + 1 < w ? p + 1 : -1, y > 0 ? p - w : -1,
                                 y + 1 < h ? p + w : -1};
      for (int q : neighbours) {
        if (q < 0 || label[static_cast<size_t>(q)] || state.data[static_cast<size_t>(q)] != kStateMatched) continue;
        if (std::abs(disparity.data[static_cast<size_t>(q)] - d) > range) continue;
        label[static_cast<size_t>(q)] = next_label;
        stack.push_back(q);
      }
    }
    if (static_cast<int>(members.size()) <= max_size)
      for (int p : members) {
        disparity.data[static_cast<size_t>(p)] = 0.f;
        state.data[static_cast<size_t>(p)] = kStateNone;
      }
  }
}

namespace {

inline void Sort2(float& a, float& b) {
  const float lo = std::min(a, b);
  b = std::max(a, b);
  a = lo;
}

// Median of 9 by a branch-free exchange network (Paeth, Graphics Gems): 19 min/max pairs.
inline float Median9(float* p) {
  Sort2(p[1], p[2]); Sort2(p[4], p[5]); Sort2(p[7], p[8]);
  Sort2(p[0], p[1]); Sort2(p[3], p[4]); Sort2(p[6], p[7]);
  Sort2(p[1], p[2]); Sort2(p[4], p[5]); Sort2(p[7], p[8]);
  Sort2(p[0], p[3]); Sort2(p[5], p[8]); Sort2(p[4], p[7]);
  Sort2(p[3], p[6]); Sort2(p[1], p[4]); Sort2(p[2], p[5]);
  Sort2(p[4], p[7]); Sort2(p[4], p[2]); Sort2(p[6], p[4]);
  Sort2(p[4], p[2]);
  return p[4];
}

}  // namespace

void MedianFilter(DisparityImage& disparity, const Image<std::uint8_t>& state, int size, int threads) {
  if (size <= 1) return;
  const int w = disparity.width, h = disparity.height, r = size / 2;
  const DisparityImage source = disparity;
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int y = 0; y < h; ++y) {
    float window[25];
    for (int x = 0; x < w; ++x) {
      if (state(x, y) != kStateMatched) continue;
      int count = 0;
      for (int v = std::max(y - r, 0); v <= std::min(y + r, h - 1); ++v) {
        const std::uint8_t* st = &state.data[static_cast<size_t>(v) * w];
        const float* d = &source.data[static_cast<size_t>(v) * w];
        for (int u = std::max(x - r, 0); u <= std::min(x + r, w - 1); ++u)
          if (st[u] == kStateMatched) window[count++] = d[u];
      }
      if (count == 9) {
        disparity(x, y) = Median9(window);
      } else {
        std::nth_element(window, window + count / 2, window + count);
        disparity(x, y) = window[count / 2];
      }
    }
  }
}

void FillHoles(DisparityImage& disparity, Image<std::uint8_t>& state, int threads) {
  const int w = disparity.width, h = disparity.height;
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int y = 0; y < h; ++y) {
    int x = 0;
    while (x < w) {
      if (state(x, y) == kStateMatched) {
        ++x;
        continue;
      }
      int end = x;
      while (end < w && state(end, y) != kStateMatched) ++end;
      // Nearest matched disparities left and right of the run [x, end).
      const float left = x > 0 ? disparity(x - 1, y) : 0.f, right = end < w ? disparity(end, y) : 0.f;
      float fill = 0.f;
      if (left > 0.f && right > 0.f)
        fill = std::min(left, right);
      else
        fill = std::max(left, right);
      if (fill > 0.f)
        for (int u = x; u < end; ++u) {
          disparity(u, y) = fill;
          state(u, y) = kStateFilled;
        }
      x = end;
    }
  }
}

}  // namespace voxfuse::stereo::detail
