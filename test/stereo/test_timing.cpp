// The speed bar: voxfuse's default matcher in no more time than OpenCV SGBM (the settings) on the
// same pair, same process, same thread count. Best of 5 alternating runs, so load from other processes hits
// both alike. Meaningless in Debug and sanitizer builds, where only voxfuse is slowed down: skipped there.
#include <voxfuse/stereo/disparity.hpp>

#include "stereo_test_util.hpp"

#include <chrono>

namespace voxfuse::stereo {
namespace {

double Seconds(const test::MiddleburyPair& pair, const DisparityConfig& config) {
  const auto start = std::chrono::steady_clock::now();
  const DisparityResult r = ComputeDisparity(pair.left, pair.right, config);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GT(r.ValidFraction(), 0.5);
  return s;
}

void ExpectFaster(const std::string& scene, int threads) {
#if !defined(NDEBUG) || defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "timing needs an optimised, uninstrumented build";
#endif
  const test::MiddleburyPair pair = test::LoadMiddlebury(scene);
  DisparityConfig ours;
  ours.num_threads = threads;
  DisparityConfig sgbm = ours;
  sgbm.method = DisparityMethod::kOpenCvSgbm;
  double best_ours = 1e9, best_sgbm = 1e9;
  for (int i = 0; i < 5; ++i) {
    best_ours = std::min(best_ours, Seconds(pair, ours));
    best_sgbm = std::min(best_sgbm, Seconds(pair, sgbm));
  }
  ::testing::Test::RecordProperty("voxfuse_seconds", std::to_string(best_ours));
  ::testing::Test::RecordProperty("sgbm_seconds", std::to_string(best_sgbm));
  EXPECT_LT(best_ours, best_sgbm) << scene << ", " << threads << " thread(s): voxfuse " << best_ours << " s, sgbm "
                                  << best_sgbm << " s";
}

TEST(DisparityTiming, TeddyFasterThanSgbmOneThread) {
  VOXFUSE_REQUIRE_DATA(test::MiddleburyDir("teddy"));
  ExpectFaster("teddy", 1);
}

TEST(DisparityTiming, ConesFasterThanSgbmTwoThreads) {
  VOXFUSE_REQUIRE_DATA(test::MiddleburyDir("cones"));
  ExpectFaster("cones", 2);
}

}  // namespace
}  // namespace voxfuse::stereo
