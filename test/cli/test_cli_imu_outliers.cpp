// voxfuse imu-outliers end to end: outliers.csv layout, --json counts, model reuse, and clear errors for a
// malformed CSV, a test log shorter than one window and a model file of the wrong kind.
#include <test_data.hpp>

#include <gtest/gtest.h>

#include "cli_run.hpp"

#include <array>
#include <cstdio>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

using voxfuse::test::JsonField;
using voxfuse::test::RunCli;
using voxfuse::test::RunResult;

namespace fs = std::filesystem;

std::vector<std::string> Lines(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

void WriteLines(const fs::path& file, const std::vector<std::string>& lines) {
  std::ofstream out(file);
  for (const auto& l : lines) out << l << "\n";
}

// A synthetic 200 Hz log: header + n rows of noise around gravity.
std::vector<std::string> SyntheticLog(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<std::string> lines = {"#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z"};
  for (int i = 0; i < n; ++i) {
    std::ostringstream row;
    row << 1000000000000LL + 5000000LL * i << "," << 0.01 * g(rng) << "," << 0.01 * g(rng) << "," << 0.01 * g(rng)
        << "," << 9.8 + 0.1 * g(rng) << "," << 0.1 * g(rng) << "," << 0.1 * g(rng);
    lines.push_back(row.str());
  }
  return lines;
}

TEST(CliImuOutliers, FlagsAFrozenSensorInTheRealLogAndReusesItsModel) {
  const auto source = voxfuse::test::DataPath("euroc_v101_stereo_imu/mav0/imu0/data.csv");
  VOXFUSE_REQUIRE_DATA("euroc_v101_stereo_imu/mav0/imu0/data.csv");
  const auto dir = voxfuse::test::ScratchDir("cli_imu_outliers");
  const auto all = Lines(source);
  ASSERT_EQ(all.size(), 29121u);  // header + 29120 samples
  std::vector<std::string> train(all.begin(), all.begin() + 14561);
  std::vector<std::string> test = {all.front()};
  test.insert(test.end(), all.begin() + 14561, all.end());
  // Freeze both sensors for 1 s: lines 5001..5200 keep their timestamps and repeat the values of line 5000.
  const std::string stuck = test[5000].substr(test[5000].find(','));
  for (int i = 5001; i <= 5200; ++i) test[i] = test[i].substr(0, test[i].find(',')) + stuck;
  WriteLines(dir / "train.csv", train);
  WriteLines(dir / "test.csv", test);

  for (const char* method : {"gmm", "mahalanobis", "kmeans"}) {
    const fs::path out = dir / method;
    const RunResult r = RunCli("imu-outliers --train " + (dir / "train.csv").string() + " --test " +
                               (dir / "test.csv").string() + " --method " + method + " --out " + out.string() +
                               " --save-model " + (dir / (std::string(method) + ".model")).string() + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto rows = Lines(out / "outliers.csv");
    ASSERT_EQ(rows.size(), 14561u);
    EXPECT_EQ(rows[0], "timestamp_ns,score,outlier");
    EXPECT_EQ(rows[1], test[1].substr(0, test[1].find(',')) + ",,0");  // before the first full window
    EXPECT_EQ(rows[199].substr(rows[199].size() - 3), ",,0");
    long flagged = 0, frozen_flagged = 0;
    for (size_t i = 200; i < rows.size(); ++i) {
      const bool flag = rows[i].back() == '1';
      flagged += flag;
      // Row i of outliers.csv is line i of test.csv: the windows ending at lines 5010..5200 hold >= 10 repeats.
      if (i >= 5010 && i <= 5200) frozen_flagged += flag;
    }
    EXPECT_EQ(JsonField(r.output, "flagged"), flagged) << method;
    EXPECT_EQ(JsonField(r.output, "windows"), 14560 - 199);
    EXPECT_EQ(frozen_flagged, 191) << method << ": every window with a frozen stretch is flagged";
    EXPECT_LE(JsonField(r.output, "flagged_fraction"), 0.05 + 400.0 / 14361) << method;  // clean rate + the fault
    EXPECT_GT(JsonField(r.output, "threshold"), 0);

    // The saved model gives the same file.
    const RunResult again = RunCli("imu-outliers --model " + (dir / (std::string(method) + ".model")).string() +
                                   " --test " + (dir / "test.csv").string() + " --out " + (dir / "again").string());
    ASSERT_EQ(again.exit_code, 0) << again.output;
    EXPECT_EQ(Lines(dir / "again" / "outliers.csv"), rows) << method;
  }
}

TEST(CliImuOutliers, ClearErrors) {
  const auto dir = voxfuse::test::ScratchDir("cli_imu_outliers_errors");
  WriteLines(dir / "train.csv", SyntheticLog(1000, 1));
  auto short_log = SyntheticLog(150, 2);
  WriteLines(dir / "short.csv", short_log);
  auto bad = SyntheticLog(500, 3);
  bad[42] = "1000000205000000,0.1,0.2,oops,9.8,0,0";
  WriteLines(dir / "bad.csv", bad);
  const std::string train = " --train " + (dir / "train.csv").string();
  const std::string out = " --out " + (dir / "out").string();

  RunResult r = RunCli("imu-outliers" + train + " --test " + (dir / "bad.csv").string() + " --method gmm" + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("bad.csv: line 43: field 4: cannot parse 'oops'"), std::string::npos) << r.output;

  r = RunCli("imu-outliers" + train + " --test " + (dir / "short.csv").string() + " --method kmeans" + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("short.csv: 150 samples, fewer than one window of 200"), std::string::npos) << r.output;

  r = RunCli("imu-outliers" + train + " --test " + (dir / "train.csv").string() + " --method kmeans --save-model " +
             (dir / "k.model").string() + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunCli("imu-outliers --model " + (dir / "k.model").string() + " --method gmm --test " +
             (dir / "train.csv").string() + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("k.model: holds a kmeans model, --method asks for gmm"), std::string::npos) << r.output;
  r = RunCli("imu-outliers --model " + (dir / "train.csv").string() + " --test " + (dir / "train.csv").string() + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("train.csv: not a voxfuse outlier model file"), std::string::npos) << r.output;

  r = RunCli("imu-outliers" + train + " --test " + (dir / "train.csv").string() + " --method forest" + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--method must be gmm, mahalanobis or kmeans"), std::string::npos) << r.output;
  r = RunCli("imu-outliers --test " + (dir / "train.csv").string() + out);
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli("imu-outliers --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("usage: voxfuse imu-outliers"), std::string::npos);
}

}  // namespace
