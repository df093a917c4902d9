// The common detector interface: thresholds from the training quantile, save/load round trip, bad model files.
#include <voxfuse/outliers/detector.hpp>

#include <voxfuse/core/error.hpp>

#include <gtest/gtest.h>

#include <random>
#include <sstream>

namespace voxfuse::outliers {
namespace {

// A synthetic 6-channel IMU-like stream: noisy rates around 0, specific force around gravity.
Eigen::MatrixXd Stream(long n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd s(n, 6);
  for (long t = 0; t < n; ++t) {
    const double slow = std::sin(0.003 * t);
    for (int c = 0; c < 3; ++c) s(t, c) = 0.2 * slow + 0.01 * g(rng);
    for (int c = 3; c < 6; ++c) s(t, c) = (c == 5 ? 9.81 : 0.0) + slow + 0.5 * g(rng);
  }
  return s;
}

DetectorConfig Config(Method method) {
  DetectorConfig c;
  c.method = method;
  c.features.window = 50;
  return c;
}

class DetectorTest : public ::testing::TestWithParam<Method> {};

TEST_P(DetectorTest, ThresholdIsTheTrainingQuantile) {
  const Eigen::MatrixXd train = Stream(4000, 1);
  const Detector det = FitDetector(train, Config(GetParam()));
  const Eigen::VectorXd scores = ScoreSamples(det, train);
  ASSERT_EQ(scores.size(), 4000 - 50 + 1);
  EXPECT_GE(scores.minCoeff(), -1e-9);
  const double flagged = (scores.array() > det.threshold).cast<double>().mean();
  // By construction (0.995 quantile interpolated between order statistics): 0.5 % of the windows to within 1/n.
  EXPECT_LE(flagged, 0.005 + 1.0 / scores.size());
  EXPECT_GE(flagged, 0.005 - 1.0 / scores.size());
}

TEST_P(DetectorTest, SaveLoadGivesIdenticalScores) {
  const Detector det = FitDetector(Stream(3000, 2), Config(GetParam()));
  std::stringstream text;
  WriteDetector(text, det);
  const Detector back = ReadDetector(text, "model.txt");
  EXPECT_EQ(back.method, det.method);
  EXPECT_EQ(back.threshold, det.threshold);
  EXPECT_EQ(back.features.window, 50);
  const Eigen::MatrixXd probe = Stream(600, 3);
  EXPECT_EQ(ScoreSamples(back, probe), ScoreSamples(det, probe));
}

TEST_P(DetectorTest, FlagsAnObviousFaultAndIsDeterministic) {
  const Eigen::MatrixXd train = Stream(4000, 4);
  const Detector a = FitDetector(train, Config(GetParam()));
  const Detector b = FitDetector(train, Config(GetParam()));
  Eigen::MatrixXd test = Stream(1000, 5);
  EXPECT_EQ(ScoreSamples(a, test), ScoreSamples(b, test));
  for (long t = 500; t < 520; ++t) test.block(t, 0, 1, 3).setConstant(2.0);  // 20 samples of 2 rad/s
  const Eigen::VectorXd scores = ScoreSamples(a, test);
  // Every window overlapping the fault [500, 520) ends at sample 500 .. 568, row = end - 49.
  for (long end = 500; end <= 568; ++end) EXPECT_GT(scores[end - 49], a.threshold) << "window ending at " << end;
}

INSTANTIATE_TEST_SUITE_P(Methods, DetectorTest, ::testing::Values(Method::kGmm, Method::kMahalanobis, Method::kKMeans),
                         [](const auto& info) { return MethodName(info.param); });

TEST(Detector, BadModelFilesNameTheSource) {
  auto expect_error = [](const std::string& text, const std::string& fragment) {
    std::istringstream in(text);
    try {
      ReadDetector(in, "m.model");
      ADD_FAILURE() << "no error for: " << text.substr(0, 60);
    } catch (const Error& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("m.model"), std::string::npos) << message;
      EXPECT_NE(message.find(fragment), std::string::npos) << message;
    }
  };
  expect_error("#timestamp [ns],w_x\n1,2,3\n", "not a voxfuse outlier model");
  expect_error("voxfuse-outlier-model 7\n", "unsupported outlier model version");
  std::stringstream good;
  WriteDetector(good, FitDetector(Stream(1000, 6), Config(Method::kKMeans)));
  const std::string text = good.str();
  expect_error(text.substr(0, text.size() / 2), "line");
  std::string bad_method = text;
  bad_method.replace(bad_method.find("kmeans"), 6, "forest");
  expect_error(bad_method, "line 2: unknown method 'forest'");
  std::string bad_number = text;
  bad_number.replace(bad_number.find("threshold_margin 1") + 17, 1, "x");
  expect_error(bad_number, "line 8: 'threshold_margin' needs a value");
  std::stringstream maha;
  WriteDetector(maha, FitDetector(Stream(1000, 6), Config(Method::kMahalanobis)));
  std::string not_spd = maha.str();
  const size_t cov = not_spd.find("covariance 18 18 ") + 17;
  not_spd.replace(cov, not_spd.find(' ', cov) - cov, "-5");  // a negative variance
  expect_error(not_spd, "covariance is not positive definite");
}

TEST(Detector, QuantileAndMethodNames) {
  Eigen::VectorXd v(5);
  v << 5, 1, 4, 2, 3;
  EXPECT_DOUBLE_EQ(Quantile(v, 0), 1);
  EXPECT_DOUBLE_EQ(Quantile(v, 1), 5);
  EXPECT_DOUBLE_EQ(Quantile(v, 0.5), 3);
  EXPECT_DOUBLE_EQ(Quantile(v, 0.875), 4.5);
  for (Method m : {Method::kGmm, Method::kMahalanobis, Method::kKMeans}) EXPECT_EQ(ParseMethod(MethodName(m)), m);
  EXPECT_THROW(ParseMethod("forest"), Error);
  DetectorConfig config = Config(Method::kGmm);
  config.threshold_quantile = 0;
  EXPECT_THROW(FitDetector(Stream(500, 1), config), Error);
  EXPECT_THROW(FitDetector(Stream(50, 1), Config(Method::kGmm)), Error);  // not more than one window
}

}  // namespace
}  // namespace voxfuse::outliers
