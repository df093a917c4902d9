// voxfuse disparity end to end on the Middlebury teddy pair, and its refusals of bad input.
#include <voxfuse/stereo/image.hpp>

#include "cli_run.hpp"
#include "stereo_test_util.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace {

namespace fs = std::filesystem;
using voxfuse::test::JsonField;
using voxfuse::test::RunCli;
using voxfuse::test::RunResult;

std::string Pair(const std::string& scene) {
  const fs::path dir = voxfuse::test::DataPath(voxfuse::test::MiddleburyDir(scene));
  return "--left " + (dir / "left.png").string() + " --right " + (dir / "right.png").string();
}

TEST(CliDisparity, TeddyWritesDisparityTimes256AndScoresIt) {
  VOXFUSE_REQUIRE_DATA(voxfuse::test::MiddleburyDir("teddy"));
  const auto dir = voxfuse::test::ScratchDir("cli_disparity");
  const fs::path gt = voxfuse::test::DataPath(voxfuse::test::MiddleburyDir("teddy")) / "disp_left_gt.png";
  const RunResult r = RunCli("disparity " + Pair("teddy") + " --max-disparity 64 --out " + (dir / "d.png").string() +
                             " --gt " + gt.string() + " --gt-scale 4 --threads 2 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_GT(JsonField(r.output, "seconds"), 0.0);
  EXPECT_NEAR(JsonField(r.output, "valid_fraction"), 1.0, 0.01);  // hole filling leaves almost nothing empty
  EXPECT_LT(JsonField(r.output, "bad2"), 0.6 * 0.267);           // the bar against SGBM's 26.7 %
  // The file is 16-bit disparity x 256 and scores as the JSON says.
  const cv::Mat png = cv::imread((dir / "d.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(png.type(), CV_16UC1);
  EXPECT_EQ(png.cols, 450);
  const auto disparity = voxfuse::stereo::ReadDisparityPng(dir / "d.png", 256.0);
  double max_d = 0;
  for (float d : disparity.data) max_d = std::max(max_d, static_cast<double>(d));
  EXPECT_GT(max_d, 40.0);  // teddy's near objects reach 52.75 px
  EXPECT_LT(max_d, 64.0);
  // SGBM through the CLI reproduces the figure.
  const RunResult s = RunCli("disparity " + Pair("teddy") + " --max-disparity 64 --method sgbm --out " +
                             (dir / "s.png").string() + " --gt " + gt.string() + " --gt-scale 4 --json");
  ASSERT_EQ(s.exit_code, 0) << s.output;
  EXPECT_NEAR(JsonField(s.output, "bad2"), 0.267, 0.005);
}

TEST(CliDisparity, BadInputIsNamed) {
  VOXFUSE_REQUIRE_DATA(voxfuse::test::MiddleburyDir("teddy"));
  const auto dir = voxfuse::test::ScratchDir("cli_disparity_bad");
  const std::string out = " --out " + (dir / "d.png").string();
  RunResult r = RunCli("disparity --left " + (dir / "none.png").string() + " --right " + (dir / "none.png").string() +
                       " --max-disparity 64" + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--left"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("none.png"), std::string::npos) << r.output;
  r = RunCli("disparity " + Pair("teddy") + " --max-disparity 60 --method sgbm" + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("multiple of 16"), std::string::npos) << r.output;
  r = RunCli("disparity " + Pair("teddy") + " --max-disparity 0" + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--max-disparity"), std::string::npos) << r.output;
  r = RunCli("disparity " + Pair("teddy") + " --max-disparity 64 --method census" + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--method"), std::string::npos) << r.output;
  // Size mismatch: a 100 x 80 right image.
  const fs::path small = dir / "small.png";
  cv::imwrite(small.string(), cv::Mat(80, 100, CV_8UC1, cv::Scalar(7)));
  const fs::path left = voxfuse::test::DataPath(voxfuse::test::MiddleburyDir("teddy")) / "left.png";
  r = RunCli("disparity --left " + left.string() + " --right " + small.string() + " --max-disparity 64" + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("100x80"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "d.png"));
  // An output folder that does not exist: error naming the file, nothing left behind.
  r = RunCli("disparity " + Pair("teddy") + " --max-disparity 64 --out " + (dir / "no" / "d.png").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no/d.png"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "no"));
}

}  // namespace
