// Fault injection alters only the fault intervals, as documented per kind; labels match brute force.
#include <voxfuse/outliers/fault_injection.hpp>

#include <voxfuse/core/error.hpp>

#include <gtest/gtest.h>

#include <random>

namespace voxfuse::outliers {
namespace {

Eigen::MatrixXd Stream(long n) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd s(n, 6);
  for (long t = 0; t < n; ++t) {
    for (int c = 0; c < 3; ++c) s(t, c) = 0.01 * g(rng);
    s.block(t, 3, 1, 3) << 9.0 + 0.1 * g(rng), 0.1 * g(rng), -3.7 + 0.1 * g(rng);
  }
  return s;
}

class FaultTest : public ::testing::TestWithParam<int> {};

TEST_P(FaultTest, ChangesOnlyTheFaultIntervalsAndIsDeterministic) {
  const auto kind = static_cast<FaultKind>(GetParam());
  const Eigen::MatrixXd clean = Stream(8000);
  Eigen::MatrixXd a = clean, b = clean;
  const auto faults = InjectFaults(a, kind, 6, 200, 42, {});
  const auto again = InjectFaults(b, kind, 6, 200, 42, {});
  ASSERT_EQ(faults.size(), 6u);
  EXPECT_EQ(a, b);
  std::vector<bool> inside(8000, false);
  long previous_end = 0;
  for (size_t i = 0; i < faults.size(); ++i) {
    const Fault& f = faults[i];
    EXPECT_EQ(f.kind, kind);
    EXPECT_EQ(f.begin, again[i].begin);
    EXPECT_GE(f.begin - previous_end, 200) << "separation";
    previous_end = f.end;
    EXPECT_GT(f.end, f.begin);
    for (long t = f.begin; t < f.end; ++t) inside[t] = true;
    // Each kind changes its interval (frozen repeats the last value before it).
    EXPECT_GT((a.middleRows(f.begin, f.end - f.begin) - clean.middleRows(f.begin, f.end - f.begin)).norm(), 0);
  }
  EXPECT_LE(previous_end, 8000 - 200);
  long changed_outside = 0;
  for (long t = 0; t < 8000; ++t) changed_outside += !inside[t] && a.row(t) != clean.row(t);
  EXPECT_EQ(changed_outside, 0) << "samples outside every fault changed";
}

INSTANTIATE_TEST_SUITE_P(Kinds, FaultTest, ::testing::Range(0, kFaultKindCount),
                         [](const auto& info) { return FaultKindName(static_cast<FaultKind>(info.param)); });

TEST(FaultInjection, KindsBehaveAsDocumented) {
  const Eigen::MatrixXd clean = Stream(6000);
  FaultConfig config;
  {
    Eigen::MatrixXd s = clean;
    for (const Fault& f : InjectFaults(s, FaultKind::kFrozen, 5, 200, 3, config)) {
      EXPECT_GE(f.end - f.begin, config.frozen_min);
      EXPECT_LE(f.end - f.begin, config.frozen_max);
      const Eigen::RowVectorXd before = s.row(f.begin - 1);
      for (long t = f.begin; t < f.end; ++t) {
        const bool gyro = s.block(t, 0, 1, 3) == before.head(3);
        const bool accel = s.block(t, 3, 1, 3) == before.tail(3);
        EXPECT_TRUE(gyro || accel);
      }
    }
  }
  {
    Eigen::MatrixXd s = clean;
    for (const Fault& f : InjectFaults(s, FaultKind::kSpike, 5, 200, 3, config)) {
      EXPECT_EQ(f.end - f.begin, 1);
      const Eigen::RowVectorXd change = s.row(f.begin) - clean.row(f.begin);
      int changed = 0;
      for (int c = 0; c < 6; ++c) changed += change[c] != 0;
      EXPECT_EQ(changed, 1);
      long channel;
      change.cwiseAbs().maxCoeff(&channel);
      const double v = std::abs(s(f.begin, channel));
      EXPECT_GE(v, channel < 3 ? config.spike_gyro_min : config.spike_accel_min);
      EXPECT_LE(v, channel < 3 ? config.spike_gyro_max : config.spike_accel_max);
    }
  }
  {
    // Tilt: the specific force keeps its norm (a rotation) and turns by up to the drawn angle (20-60 degrees).
    Eigen::MatrixXd s = clean;
    for (const Fault& f : InjectFaults(s, FaultKind::kTilt, 5, 200, 3, config)) {
      double largest = 0;
      for (long t = f.begin; t < f.end; ++t) {
        const Eigen::Vector3d before = clean.block(t, 3, 1, 3).transpose(), after = s.block(t, 3, 1, 3).transpose();
        EXPECT_NEAR(after.norm(), before.norm(), 1e-9);
        largest = std::max(largest, std::acos(std::min(1.0, before.normalized().dot(after.normalized()))));
      }
      EXPECT_GE(largest * 180 / M_PI, config.tilt_angle_min_deg - 0.5);
      EXPECT_LE(largest * 180 / M_PI, config.tilt_angle_max_deg + 0.5);
    }
  }
}

TEST(FaultInjection, WindowLabelsMatchBruteForce) {
  const std::vector<Fault> faults = {{FaultKind::kSpike, 300, 301}, {FaultKind::kTilt, 700, 900}};
  const int w = 100;
  const auto labels = WindowLabels(faults, 1200, w);
  ASSERT_EQ(labels.size(), 1200u - w + 1);
  for (long i = 0; i < static_cast<long>(labels.size()); ++i) {
    bool overlap = false;
    for (const Fault& f : faults)
      for (long t = i; t < i + w; ++t) overlap |= t >= f.begin && t < f.end;
    EXPECT_EQ(labels[i] != 0, overlap) << "window " << i;
  }
}

TEST(FaultInjection, TooManyFaultsForTheStreamIsAnError) {
  Eigen::MatrixXd s = Stream(1000);
  EXPECT_THROW(InjectFaults(s, FaultKind::kSpike, 10, 200, 1), Error);
  Eigen::MatrixXd five(100, 5);
  EXPECT_THROW(InjectFaults(five, FaultKind::kSpike, 1, 10, 1), Error);
}

}  // namespace
}  // namespace voxfuse::outliers
