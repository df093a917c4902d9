// The matchers on the real Middlebury pairs (against OpenCV SGBM with the settings) and on synthetic
// pairs with known disparity: sub-pixel accuracy, the left-right check at an occlusion, determinism, errors.
#include <voxfuse/stereo/disparity.hpp>
#include <voxfuse/stereo/evaluation.hpp>

#include "stereo_test_util.hpp"

#include <cmath>

namespace voxfuse::stereo {
namespace {

using test::ExpectErrorWith;

struct Scores {
  double voxfuse = 0, sgbm = 0;
};

Scores Bad2(const std::string& scene) {
  const test::MiddleburyPair pair = test::LoadMiddlebury(scene);
  DisparityConfig config;  // defaults: 64 disparities, uniqueness 10, speckle 100 / 2, left-right 1 px
  const DisparityResult ours = ComputeDisparity(pair.left, pair.right, config);
  config.method = DisparityMethod::kOpenCvSgbm;  // block 5, P1 = 8*3*25, P2 = 32*3*25, MODE_HH: the issue's
  const DisparityResult sgbm = ComputeDisparity(pair.left, pair.right, config);
  return {EvaluateDisparity(ours.disparity, pair.gt, 2.0).BadRate(),
          EvaluateDisparity(sgbm.disparity, pair.gt, 2.0).BadRate()};
}

// The bar: bad-2 at most 0.6x SGBM's. SGBM must reproduce the figures (26.7 %, 22.3 % with
// OpenCV 4.6), so the comparison is against the documented baseline. Measured: voxfuse 6.6 % / 7.7 %.
TEST(MiddleburyDisparity, TeddyBad2Below60PercentOfSgbm) {
  VOXFUSE_REQUIRE_DATA(test::MiddleburyDir("teddy"));
  const Scores s = Bad2("teddy");
  EXPECT_NEAR(s.sgbm, 0.267, 0.005);
  EXPECT_LT(s.voxfuse, 0.6 * s.sgbm) << "voxfuse " << s.voxfuse << ", sgbm " << s.sgbm;
}

TEST(MiddleburyDisparity, ConesBad2Below60PercentOfSgbm) {
  VOXFUSE_REQUIRE_DATA(test::MiddleburyDir("cones"));
  const Scores s = Bad2("cones");
  EXPECT_NEAR(s.sgbm, 0.223, 0.005);
  EXPECT_LT(s.voxfuse, 0.6 * s.sgbm) << "voxfuse " << s.voxfuse << ", sgbm " << s.sgbm;
}

// Confidence means something: on teddy, correct matches (error <= 1 px) are more confident than wrong ones,
// and BM (OpenCV's simplest) is worse than voxfuse but far from random.
TEST(MiddleburyDisparity, ConfidenceSeparatesGoodFromBadAndBmRuns) {
  VOXFUSE_REQUIRE_DATA(test::MiddleburyDir("teddy"));
  const test::MiddleburyPair pair = test::LoadMiddlebury("teddy");
  DisparityConfig config;
  config.fill_holes = false;
  const DisparityResult r = ComputeDisparity(pair.left, pair.right, config);
  double good = 0, bad = 0;
  size_t n_good = 0, n_bad = 0;
  for (size_t i = 0; i < r.disparity.data.size(); ++i) {
    if (pair.gt.data[i] <= 0 || r.status.data[i] != static_cast<std::uint8_t>(PixelStatus::kMatched)) continue;
    const bool correct = std::abs(r.disparity.data[i] - pair.gt.data[i]) <= 1.0f;
    (correct ? good : bad) += r.confidence.data[i];
    ++(correct ? n_good : n_bad);
  }
  ASSERT_GT(n_bad, 100u);
  EXPECT_GT(good / static_cast<double>(n_good), 1.2 * bad / static_cast<double>(n_bad));
  // Without hole filling some pixels have no estimate (occlusions), the rest are matched.
  EXPECT_LT(r.ValidFraction(), 0.97);
  EXPECT_NEAR(r.ValidFraction(), r.MatchedFraction(), 1e-12);
  config.method = DisparityMethod::kOpenCvBm;
  const DisparityResult bm = ComputeDisparity(pair.left, pair.right, config);
  const double bm_bad2 = EvaluateDisparity(bm.disparity, pair.gt, 2.0).BadRate();
  EXPECT_GT(bm_bad2, 0.2);
  EXPECT_LT(bm_bad2, 0.7);
}

// A band-limited texture shifted by a known fractional disparity: the equiangular fit through the aggregated
// costs recovers it. What remains is pixel-locking (a bias toward whole pixels, largest near quarter pixels:
// measured 0.12-0.14 px); the issue asks for < 0.2 px. At whole and half pixels the bias vanishes by symmetry.
TEST(SyntheticDisparity, SubPixelErrorBelowPointTwoPixel) {
  const int w = 200, h = 120;
  const Image<float> texture = test::SmoothTexture(w + 40, h, 7);
  for (double shift : {10.0, 10.25, 10.5, 10.75, 17.3}) {
    Image<float> left(w, h), right(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        left(x, y) = test::Sample(texture, x + 20.0, y);
        right(x, y) = test::Sample(texture, x + 20.0 + shift, y);  // x_right = x_left - shift
      }
    DisparityConfig config;
    config.num_disparities = 32;
    const DisparityResult r = ComputeDisparity(test::ToGrey(left), test::ToGrey(right), config);
    double error = 0, bias = 0;
    size_t n = 0;
    for (int y = 8; y < h - 8; ++y)
      for (int x = 40; x < w - 8; ++x) {
        if (r.status(x, y) != static_cast<std::uint8_t>(PixelStatus::kMatched)) continue;
        error += std::abs(r.disparity(x, y) - shift);
        bias += r.disparity(x, y) - shift;
        ++n;
      }
    ASSERT_GT(n, static_cast<size_t>(0.9 * (h - 16) * (w - 48))) << "shift " << shift;
    EXPECT_LT(error / static_cast<double>(n), 0.2) << "shift " << shift << ", bias " << bias / static_cast<double>(n);
  }
}

// A textured square at disparity 20 in front of a textured wall at disparity 8: the 12 px band left of the
// square is seen by the left camera only. The left-right check must remove it; hole filling gives it the wall's
// disparity (the background an occlusion belongs to).
TEST(SyntheticDisparity, LeftRightCheckRemovesOcclusion) {
  const int w = 220, h = 140, x0 = 100, x1 = 160, y0 = 40, y1 = 100, near = 20, far = 8;
  const Image<float> wall = test::SmoothTexture(w + 40, h, 11), square = test::SmoothTexture(w + 40, h, 12);
  Image<float> left(w, h), right(w, h);
  auto in_square_rows = [&](int y) { return y >= y0 && y < y1; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      left(x, y) = in_square_rows(y) && x >= x0 && x < x1 ? square(x, y) : wall(x, y);
      // The right camera sees the square at x - near and the wall at x - far.
      right(x, y) = in_square_rows(y) && x + near >= x0 && x + near < x1 ? square(x + near, y) : wall(x + far, y);
    }
  const GreyImage l = test::ToGrey(left), r = test::ToGrey(right);
  auto band_stats = [&](const DisparityResult& result, size_t& matched, size_t& near_far) {
    matched = near_far = 0;
    for (int y = y0 + 4; y < y1 - 4; ++y)
      for (int x = x0 - (near - far) + 2; x < x0 - 2; ++x) {
        matched += result.status(x, y) == static_cast<std::uint8_t>(PixelStatus::kMatched);
        near_far += std::abs(result.disparity(x, y) - far) <= 1.0f;
      }
  };
  const size_t band = static_cast<size_t>((y1 - y0 - 8) * (near - far - 4));
  DisparityConfig config;
  config.num_disparities = 32;
  config.fill_holes = false;
  size_t matched = 0, background = 0;
  band_stats(ComputeDisparity(l, r, config), matched, background);
  EXPECT_LT(matched, band / 10) << "occluded pixels kept by the left-right check";
  config.lr_max_diff = -1;
  config.uniqueness_percent = 0;
  band_stats(ComputeDisparity(l, r, config), matched, background);
  EXPECT_GT(matched, band / 2) << "without the check the band is matched (wrongly): the test can fail";
  config = DisparityConfig{};
  config.num_disparities = 32;
  const DisparityResult filled = ComputeDisparity(l, r, config);
  band_stats(filled, matched, background);
  EXPECT_GT(background, band * 9 / 10);
  // Away from the band, the two planes are recovered.
  EXPECT_NEAR(filled.disparity((x0 + x1) / 2, (y0 + y1) / 2), near, 0.5);
  EXPECT_NEAR(filled.disparity(40, 20), far, 0.5);
}

TEST(MiddleburyDisparity, ThreadCountDoesNotChangeTheResult) {
  VOXFUSE_REQUIRE_DATA(test::MiddleburyDir("cones"));
  const test::MiddleburyPair pair = test::LoadMiddlebury("cones");
  DisparityConfig config;
  config.num_threads = 1;
  const DisparityResult one = ComputeDisparity(pair.left, pair.right, config);
  for (int threads : {2, 3}) {
    config.num_threads = threads;
    const DisparityResult more = ComputeDisparity(pair.left, pair.right, config);
    EXPECT_EQ(one.disparity.data, more.disparity.data) << threads << " threads";
    EXPECT_EQ(one.confidence.data, more.confidence.data) << threads << " threads";
    EXPECT_EQ(one.status.data, more.status.data) << threads << " threads";
  }
  // A workspace reused across frames of different sizes and thread counts changes nothing either.
  DisparityWorkspace workspace;
  const GreyImage left = ToGrey(pair.left), right = ToGrey(pair.right);
  config.num_threads = 2;
  ComputeDisparity(GreyImage(100, 50, 9), GreyImage(100, 50, 9), config, workspace);
  EXPECT_EQ(ComputeDisparity(left, right, config, workspace).disparity.data, one.disparity.data);
  config.num_threads = 1;
  ComputeDisparity(GreyImage(600, 400, 9), GreyImage(600, 400, 9), config, workspace);
  EXPECT_EQ(ComputeDisparity(left, right, config, workspace).disparity.data, one.disparity.data);
}

TEST(Disparity, BadInputNamesTheParameter) {
  const GreyImage a(64, 48, 100), b(60, 48, 100);
  ExpectErrorWith([&] { ComputeDisparity(a, b); }, {"64x48", "60x48"});
  ExpectErrorWith([&] { ComputeDisparity(GreyImage(), a); }, {"left image is empty"});
  DisparityConfig c;
  c.num_disparities = 0;
  ExpectErrorWith([&] { ComputeDisparity(a, a, c); }, {"num_disparities"});
  c = DisparityConfig{};
  c.method = DisparityMethod::kOpenCvSgbm;
  c.num_disparities = 60;
  ExpectErrorWith([&] { ComputeDisparity(a, a, c); }, {"multiple of 16", "60"});
  c = DisparityConfig{};
  c.p2 = 500;
  ExpectErrorWith([&] { ComputeDisparity(a, a, c); }, {"p2"});
  c = DisparityConfig{};
  c.median_size = 4;
  ExpectErrorWith([&] { ComputeDisparity(a, a, c); }, {"median_size"});
  c = DisparityConfig{};
  c.method = DisparityMethod::kOpenCvBm;
  c.block_size = 3;
  ExpectErrorWith([&] { ComputeDisparity(a, a, c); }, {"block_size", "BM"});
  EXPECT_EQ(ParseMethod("sgbm"), DisparityMethod::kOpenCvSgbm);
  ExpectErrorWith([&] { ParseMethod("census"); }, {"'census'", "voxfuse, bm or sgbm"});
}

TEST(Disparity, PngRoundTripKeepsQuarterPixels) {
  const auto dir = test::ScratchDir("disparity_png");
  DisparityImage d(5, 2, 0.f);
  d(1, 0) = 12.25f;
  d(2, 0) = 255.99f;
  d(3, 1) = 300.f;  // beyond 65535 / 256: none
  d(4, 1) = -3.f;
  WriteDisparityPng(dir / "d.png", d);
  const DisparityImage back = ReadDisparityPng(dir / "d.png", 256.0);
  EXPECT_FLOAT_EQ(back(1, 0), 12.25f);
  EXPECT_NEAR(back(2, 0), 255.99f, 1.0f / 512);
  EXPECT_EQ(back(3, 1), 0.f);
  EXPECT_EQ(back(4, 1), 0.f);
  EXPECT_EQ(back(0, 0), 0.f);
  ExpectErrorWith([&] { WriteDisparityPng(dir / "missing" / "d.png", d); }, {"missing"});
  ExpectErrorWith([&] { ReadDisparityPng(dir / "none.png", 256.0); }, {"none.png", "no such"});
  const DisparityErrors e = EvaluateDisparity(back, d, 2.0);
  EXPECT_EQ(e.gt_pixels, 3u);  // 12.25, 255.99 and 300 (not representable: read back as none, so bad)
  EXPECT_EQ(e.bad, 1u);
  EXPECT_EQ(e.estimated, 2u);
}

}  // namespace
}  // namespace voxfuse::stereo
