// Window features against brute-force recomputation of every window.
#include <voxfuse/outliers/window_features.hpp>

#include <voxfuse/core/error.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace voxfuse::outliers {
namespace {

// Quantised noisy signal with an offset (exercises the running sums' shift) and a frozen stretch.
Eigen::MatrixXd Signal(long n, double offset) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd s(n, 6);
  for (long t = 0; t < n; ++t)
    for (int c = 0; c < 6; ++c)
      s(t, c) = offset * (c + 1) + std::round((0.1 * (c + 1) * g(rng) + std::sin(0.01 * t * (c + 1))) * 500) / 500;
  for (long t = n / 3; t < n / 3 + 40; ++t) s.block(t, 0, 1, 3) = s.block(n / 3 - 1, 0, 1, 3);  // gyro frozen
  return s;
}

Eigen::RowVectorXd BruteForce(const Eigen::MatrixXd& s, long begin, int w, double floor) {
  std::vector<double> f;
  for (int c = 0; c < 6; ++c) {
    double mean = 0;
    for (long t = begin; t < begin + w; ++t) mean += s(t, c);
    f.push_back(mean / w);
  }
  for (int c = 0; c < 6; ++c) {
    double var = 0;
    for (long t = begin; t < begin + w; ++t) var += (s(t, c) - f[c]) * (s(t, c) - f[c]);
    f.push_back(std::log(var / (w - 1) + floor));
  }
  for (int sensor = 0; sensor < 2; ++sensor) {
    double energy = 0;
    for (long t = begin + 1; t < begin + w; ++t)
      energy += (s.block(t, 3 * sensor, 1, 3) - s.block(t - 1, 3 * sensor, 1, 3)).squaredNorm();
    f.push_back(std::log(energy / (w - 1) + floor));
  }
  for (int sensor = 0; sensor < 2; ++sensor) {
    double largest = 0;
    for (long t = begin + 1; t < begin + w; ++t)
      largest = std::max(largest, (s.block(t, 3 * sensor, 1, 3) - s.block(t - 1, 3 * sensor, 1, 3)).norm());
    f.push_back(std::log(largest + std::sqrt(floor)));
  }
  for (int sensor = 0; sensor < 2; ++sensor) {
    int repeats = 0;
    for (long t = begin + 1; t < begin + w; ++t)
      repeats += s.block(t, 3 * sensor, 1, 3) == s.block(t - 1, 3 * sensor, 1, 3);
    f.push_back(std::log1p(repeats));
  }
  return Eigen::Map<Eigen::RowVectorXd>(f.data(), static_cast<long>(f.size()));
}

TEST(WindowFeatures, MatchBruteForceOnEveryWindow) {
  for (double offset : {0.0, 1000.0}) {
    const Eigen::MatrixXd s = Signal(1500, offset);
    WindowFeatureConfig config;
    config.window = 64;
    const Eigen::MatrixXd f = WindowFeatures(s, config);
    ASSERT_EQ(f.rows(), 1500 - 64 + 1);
    ASSERT_EQ(f.cols(), FeatureCount(config, 6));
    ASSERT_EQ(FeatureNames(config, 6).size(), 18u);
    double worst = 0;
    for (long i = 0; i < f.rows(); ++i) {
      const Eigen::RowVectorXd b = BruteForce(s, i, config.window, config.variance_floor);
      // Means: the running sum's rounding (~1e-16 relative to the offset per step, re-summed every window).
      // Log features: relative error of the variance, ~1e-16 * offset^2 / variance ~ 1e-8 at offset 1000.
      for (int j = 0; j < 6; ++j) worst = std::max(worst, std::abs(f(i, j) - b[j]) / (1 + offset));
      for (int j = 6; j < 18; ++j) worst = std::max(worst, std::abs(f(i, j) - b[j]));
      ASSERT_EQ(f.row(i).tail(2), b.tail(2)) << "repeat counts are exact, window " << i;
    }
    EXPECT_LT(worst, 1e-7) << "offset " << offset;
  }
}

TEST(WindowFeatures, FrozenStretchCountsRepeats) {
  const Eigen::MatrixXd s = Signal(600, 0);
  WindowFeatureConfig config;
  config.window = 100;
  const Eigen::MatrixXd f = WindowFeatures(s, config);
  // The 40 frozen gyro samples start at 200: the window [150, 250) holds all 40 repeats, the accel none.
  EXPECT_DOUBLE_EQ(f(150, 16), std::log1p(40.0));
  EXPECT_DOUBLE_EQ(f(150, 17), 0.0);
  EXPECT_DOUBLE_EQ(f(0, 16), 0.0);
}

TEST(WindowFeatures, GroupsCanBeSwitchedOffAndBadInputIsRejected) {
  WindowFeatureConfig config;
  config.window = 10;
  config.mean = config.log_diff_energy = config.log_max_diff = config.repeats = false;
  EXPECT_EQ(FeatureCount(config, 4), 4);  // variance only: any channel count
  const Eigen::MatrixXd s = Eigen::MatrixXd::Random(30, 4);
  const Eigen::MatrixXd f = WindowFeatures(s, config);
  EXPECT_EQ(f.rows(), 21);
  EXPECT_EQ(f.cols(), 4);
  config.repeats = true;
  EXPECT_THROW(FeatureCount(config, 4), Error);  // per-sensor features need groups of 3
  WindowFeatureConfig defaults;
  EXPECT_THROW(WindowFeatures(Eigen::MatrixXd::Random(199, 6), defaults), Error);
  defaults.window = 2;
  EXPECT_THROW(FeatureCount(defaults, 6), Error);
}

}  // namespace
}  // namespace voxfuse::outliers
