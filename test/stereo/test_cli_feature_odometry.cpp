// The 2D-matching pipelines through voxfuse stereo on the real clips: ReconstructionFromStereo (2D features + PnP),
// EstimationFromStereo (the same + least squares over a window of poses) and AdjustmentFromStereo (the same front
// end + bundle adjustment of a window of poses and tracked points). Drift on both KITTI clips, the
// static EuRoC sensor, per-frame figures of merit, and poses independent of the thread count.
#include "cli_run.hpp"
#include "stereo_test_util.hpp"

#include <fstream>
#include <sstream>

namespace {

namespace fs = std::filesystem;
using voxfuse::test::JsonField;
using voxfuse::test::RunCli;
using voxfuse::test::RunResult;

class CliFeatureOdometry : public ::testing::TestWithParam<std::string> {
 protected:
  std::string Pipeline() const { return " --pipeline " + GetParam(); }
  fs::path Scratch(const std::string& name) const { return voxfuse::test::ScratchDir(name + "_" + GetParam()); }
  RunResult RunClip(const std::string& source, const fs::path& out) const {
    return RunCli("stereo " + source + Pipeline() + " --threads 2 --out " + out.string() + " --json");
  }
};

std::string ReadAll(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The whole 20-frame clip, no frame lost. Bars from the measurement (bench/stereo/RESULTS.md, 2026-12-22):
// kitti06 1.39 % (Reconstruction) and 1.42 % (Estimation) of 22.7 m (with the measured disparity offset 1.01 /
// 1.10 %, Adjustment 1.13 %), so 2.5 % leaves room for a different OpenCV build's ORB / RANSAC; the issue's
// best-pipeline bar is 1.5 %, which all three meet here.
TEST_P(CliFeatureOdometry, Kitti06Drift) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti06");
  const auto dir = Scratch("cli_feature_k06");
  const RunResult r = RunClip("--kitti " + voxfuse::test::DataPath("stereo_vo_kitti06").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(JsonField(r.output, "frames"), 20.0);
  EXPECT_EQ(JsonField(r.output, "lost_frames"), 0.0);
  EXPECT_LT(JsonField(r.output, "drift_percent"), 2.5);
  EXPECT_LT(JsonField(r.output, "max_rotation_error_deg"), 1.5);  // measured 0.79 deg
  for (const char* file : {"poses.txt", "trajectory.txt", "map.vdb", "mesh.ply", "fom.jsonl"})
    EXPECT_TRUE(fs::is_regular_file(dir / file)) << file;
}

// kitti01 (mostly distant structure, median feature disparity 5-13 px): 5.80 % / 5.26 % with the calib.txt as
// read, whose P0/P1 miss a disparity offset of ~0.85 px (every step 3-10 % too long); with the offset the CLI
// measures from the first 10 frames (--disparity-offset auto) 2.0-2.7 % (RESULTS.md, 2026-12-22), and 1.55 % with
// the bundle adjustment (AdjustmentFromStereo). The bar, 3.5 %, fails without the offset; the issue's
// best-pipeline 1.5 % is not reached here.
TEST_P(CliFeatureOdometry, Kitti01Drift) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti01");
  const auto dir = Scratch("cli_feature_k01");
  const RunResult r = RunClip("--kitti " + voxfuse::test::DataPath("stereo_vo_kitti01").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(JsonField(r.output, "lost_frames"), 0.0);
  EXPECT_LT(JsonField(r.output, "drift_percent"), 3.5);
  EXPECT_NEAR(JsonField(r.output, "disparity_offset_px"), 0.85, 0.15);  // ground-truth motion: 0.82-0.93 px
  EXPECT_LT(JsonField(r.output, "max_rotation_error_deg"), 1.5);  // measured 0.62 deg over a 51 deg turn
}

// The EuRoC sensor is static over the 25 pairs: the bars, 1 cm and 0.2 deg (measured 2.8 mm, 0.11 deg
// Reconstruction; 3.1 mm, 0.17 deg Estimation; 3.1 mm, 0.16 deg Adjustment).
TEST_P(CliFeatureOdometry, EurocStaticSensorStaysPut) {
  VOXFUSE_REQUIRE_DATA("euroc_v101_stereo_imu");
  const auto dir = Scratch("cli_feature_euroc");
  const RunResult r = RunClip("--euroc " + voxfuse::test::DataPath("euroc_v101_stereo_imu").string(), dir);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(JsonField(r.output, "lost_frames"), 0.0);
  EXPECT_LT(JsonField(r.output, "max_translation_error_m"), 0.01);
  EXPECT_LT(JsonField(r.output, "max_rotation_error_deg"), 0.2);
}

// Six frames at 1 and 2 threads: byte-identical poses (fixed RANSAC seed, OpenCV's results do not depend on its
// thread count); each fom line carries the figures of merit for features, matches and PnP.
TEST_P(CliFeatureOdometry, ThreadsGiveIdenticalPosesAndFiguresOfMerit) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti06");
  const std::string kitti = "stereo --kitti " + voxfuse::test::DataPath("stereo_vo_kitti06").string() + Pipeline() +
                            " --frames 6 --json --out ";
  const auto one = Scratch("cli_feature_t1"), two = Scratch("cli_feature_t2");
  const RunResult r1 = RunCli(kitti + one.string() + " --threads 1");
  const RunResult r2 = RunCli(kitti + two.string() + " --threads 2");
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  const std::string poses = ReadAll(one / "poses.txt");
  EXPECT_FALSE(poses.empty());
  EXPECT_EQ(poses, ReadAll(two / "poses.txt"));
  std::ifstream fom(one / "fom.jsonl");
  std::string line;
  size_t lines = 0;
  while (std::getline(fom, line)) {
    ++lines;
    for (const char* key : {"\"mean_response\"", "\"distance_ratio\"", "\"inlier_percent\"", "\"stereo_matches\""})
      EXPECT_NE(line.find(key), std::string::npos) << key << " in " << line;
    if (lines > 1) {  // frames after the first were matched to their predecessor with most PnP pairs inliers
      EXPECT_GT(JsonField(line, "inlier_percent"), 50.0) << line;
      EXPECT_GT(JsonField(line, "distance_ratio"), 0.0) << line;
    }
  }
  EXPECT_EQ(lines, 6u);
}

INSTANTIATE_TEST_SUITE_P(Pipelines, CliFeatureOdometry,
                         ::testing::Values(std::string("ReconstructionFromStereo"), std::string("EstimationFromStereo"),
                                           std::string("AdjustmentFromStereo")));

}  // namespace
