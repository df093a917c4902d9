// The evaluation of bench/outliers/RESULTS.md on the real EuRoC V1_01 IMU log: train on the first half, inject
// faults of each kind into the second half over 5 seeds; each method must reach performance >= 0.80 averaged over
// kinds and seeds while flagging <= 5 % of the clean test windows.
#include <voxfuse/io/imu_csv.hpp>
#include <voxfuse/outliers/evaluation.hpp>

#include <test_data.hpp>

#include <gtest/gtest.h>

namespace voxfuse::outliers {
namespace {

const char* kLog = "euroc_v101_stereo_imu/mav0/imu0/data.csv";

TEST(OutliersEuroc, EachMethodReachesTheTargetOnInjectedFaults) {
  VOXFUSE_REQUIRE_DATA(kLog);
  const io::ImuLog log = io::ReadEurocImuCsv(test::DataPath(kLog));
  const std::vector<Method> methods = {Method::kGmm, Method::kMahalanobis, Method::kKMeans};
  const EvaluationConfig config;  // seeds 1..5, 8 faults per (kind, seed), train on the first half
  ASSERT_GE(config.seeds.size(), 5u);
  const EvaluationResult r = Evaluate(log.samples, methods, DetectorConfig{}, config);
  ASSERT_EQ(r.rows.size(), methods.size() * kFaultKindCount * config.seeds.size());
  for (size_t m = 0; m < methods.size(); ++m) {
    const std::string name = MethodName(methods[m]);
    double performance = 0;
    for (int k = 0; k < kFaultKindCount; ++k) {
      double kind_performance = 0;
      int count = 0;
      for (const auto& row : r.rows) {
        if (row.method != methods[m] || row.kind != static_cast<FaultKind>(k)) continue;
        kind_performance += row.counts.Performance();
        ++count;
      }
      kind_performance /= count;
      performance += kind_performance / kFaultKindCount;
      const std::string kind = FaultKindName(static_cast<FaultKind>(k));
      ::testing::Test::RecordProperty(name + "_" + kind, std::to_string(kind_performance));
      // Per kind the measured minimum is 0.82 (skid, RESULTS.md); 0.75 catches a kind that stops being detected.
      EXPECT_GE(kind_performance, 0.75) << name << " " << kind;
    }
    ::testing::Test::RecordProperty(name + "_performance", std::to_string(performance));
    ::testing::Test::RecordProperty(name + "_clean_flag_rate", std::to_string(r.clean[m].second.CleanFlagRate()));
    EXPECT_GE(performance, 0.80) << name;
    EXPECT_LE(r.clean[m].second.CleanFlagRate(), 0.05) << name;
    EXPECT_EQ(r.clean[m].second.true_positive + r.clean[m].second.false_negative, 0);  // the clean part has no labels
  }
}

}  // namespace
}  // namespace voxfuse::outliers
