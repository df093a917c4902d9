// Shared by the stereo tests: the Middlebury pairs, synthetic textured pairs, error-message checks.
#pragma once

#include <voxfuse/core/error.hpp>
#include <voxfuse/io/image_io.hpp>
#include <voxfuse/stereo/image.hpp>

#include <gtest/gtest.h>
#include <test_data.hpp>

#include <random>
#include <string>

namespace voxfuse::test {

struct MiddleburyPair {
  RgbImage left, right;
  stereo::DisparityImage gt;  ///< left ground truth [px], 0 = unknown
};

inline std::string MiddleburyDir(const std::string& scene) { return "stereo_disparity_gt/" + scene; }

inline MiddleburyPair LoadMiddlebury(const std::string& scene) {
  const auto dir = DataPath(MiddleburyDir(scene));
  return {io::ReadRgb(dir / "left.png"), io::ReadRgb(dir / "right.png"),
          stereo::ReadDisparityPng(dir / "disp_left_gt.png", 4.0)};
}

/// Band-limited random texture: uniform noise smoothed by a 3x3 box twice (so linear interpolation at
/// fractional shifts stays close to the true shifted signal), stretched to 20..235.
inline Image<float> SmoothTexture(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uniform(0.f, 1.f);
  Image<float> t(width, height);
  for (auto& v : t.data) v = uniform(rng);
  for (int pass = 0; pass < 2; ++pass) {
    Image<float> s(width, height);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        float sum = 0;
        int n = 0;
        for (int j = -1; j <= 1; ++j)
          for (int i = -1; i <= 1; ++i) {
            const int u = x + i, v = y + j;
            if (u < 0 || v < 0 || u >= width || v >= height) continue;
            sum += t(u, v);
            ++n;
          }
        s(x, y) = sum / static_cast<float>(n);
      }
    t = s;
  }
  float lo = 1e9f, hi = -1e9f;
  for (float v : t.data) lo = std::min(lo, v), hi = std::max(hi, v);
  for (auto& v : t.data) v = 20.f + 215.f * (v - lo) / (hi - lo);
  return t;
}

/// Texture sampled at (x + shift, y) by linear interpolation (clamped at the right border).
inline float Sample(const Image<float>& t, double x, int y) {
  x = std::clamp(x, 0.0, t.width - 1.0);
  const int x0 = std::min(static_cast<int>(x), t.width - 2);
  const double a = x - x0;
  return static_cast<float>((1 - a) * t(x0, y) + a * t(x0 + 1, y));
}

inline stereo::GreyImage ToGrey(const Image<float>& t) {
  stereo::GreyImage g(t.width, t.height);
  for (size_t i = 0; i < t.data.size(); ++i) g.data[i] = static_cast<std::uint8_t>(std::lround(t.data[i]));
  return g;
}

/// Runs `f`, expects voxfuse::Error whose message contains every fragment.
template <typename F>
void ExpectErrorWith(F&& f, std::initializer_list<std::string> fragments) {
  try {
    f();
    ADD_FAILURE() << "expected voxfuse::Error";
  } catch (const Error& e) {
    const std::string message = e.what();
    for (const auto& fragment : fragments)
      EXPECT_NE(message.find(fragment), std::string::npos) << "message lacks '" << fragment << "': " << message;
  }
}

}  // namespace voxfuse::test
