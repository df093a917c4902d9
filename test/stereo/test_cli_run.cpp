// voxfuse run FILE: a shipped pipeline file run directly gives the poses of voxfuse stereo --pipeline NAME, its
// fom.jsonl carries one object per stage, --set overrides reach the stage, and bad files are named.
#include "cli_run.hpp"
#include "stereo_test_util.hpp"

#include <fstream>
#include <sstream>

namespace {

namespace fs = std::filesystem;
using voxfuse::test::JsonField;
using voxfuse::test::RunCli;
using voxfuse::test::RunResult;

const fs::path kPipelines = VOXFUSE_PIPELINES;

std::string ReadAll(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Kitti06() { return " --kitti " + voxfuse::test::DataPath("stereo_vo_kitti06").string(); }

TEST(CliRun, PipelineFileEqualsThePipelineName) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti06");
  const auto by_file = voxfuse::test::ScratchDir("cli_run_file"), by_name = voxfuse::test::ScratchDir("cli_run_name");
  const std::string file = (kPipelines / "DenseRegistrationFromStereo.yaml").string();
  const RunResult a = RunCli("run " + file + Kitti06() + " --frames 4 --threads 2 --json --out " + by_file.string());
  const RunResult b = RunCli("stereo --pipeline DenseRegistrationFromStereo" + Kitti06() +
                             " --frames 4 --threads 2 --json --out " + by_name.string());
  ASSERT_EQ(a.exit_code, 0) << a.output;
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_EQ(JsonField(a.output, "frames"), 4.0);
  EXPECT_EQ(JsonField(a.output, "lost_frames"), 0.0);
  EXPECT_NE(a.output.find("\"pipeline\": \"DenseRegistrationFromStereo\""), std::string::npos) << a.output;
  const std::string poses = ReadAll(by_file / "poses.txt");
  EXPECT_EQ(std::count(poses.begin(), poses.end(), '\n'), 4);
  EXPECT_EQ(poses, ReadAll(by_name / "poses.txt"));
  std::ifstream fom(by_file / "fom.jsonl");
  std::string line;
  size_t lines = 0;
  while (std::getline(fom, line)) {
    ++lines;
    for (const char* key : {"\"disparity\": {", "\"registration\": {", "\"fusion\": {", "\"matched_fraction\"",
                            "\"used_fraction\"", "\"voxel_updates\"", "\"seconds\"", "\"tracked\": true"})
      EXPECT_NE(line.find(key), std::string::npos) << key << " in " << line;
  }
  EXPECT_EQ(lines, 4u);
  // An override reaches its stage: a coarser cloud stride registers other points, so other poses.
  const auto strided = voxfuse::test::ScratchDir("cli_run_set");
  const RunResult c = RunCli("run " + file + Kitti06() + " --frames 2 --threads 2 --set registration.pixel_stride=5"
                             " --out " + strided.string());
  ASSERT_EQ(c.exit_code, 0) << c.output;
  const std::string first_two = poses.substr(0, poses.find('\n', poses.find('\n') + 1) + 1);
  EXPECT_NE(ReadAll(strided / "poses.txt"), first_two);
}

// AdjustmentFromStereo (PnP chain + bundle adjustment of the last 5 poses) on kitti01's first 8 frames (7.0 m):
// no frame lost, and the window adjusts every frame after the first (observations in, robust cost down). Drift
// measured 2026-12-22: 1.55 % with the adjustment, 2.50 % (EstimationFromStereo) and 2.66 %
// (ReconstructionFromStereo) without, same front end and offset; the 2.2 % bar leaves 0.65 points for another
// OpenCV build's ORB / RANSAC and fails the PnP chain alone, so it checks that the adjustment does its part.
TEST(CliRun, AdjustmentFromStereoShortClip) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti01");
  const auto dir = voxfuse::test::ScratchDir("cli_run_adjustment");
  const RunResult r = RunCli("run AdjustmentFromStereo --kitti " +
                             voxfuse::test::DataPath("stereo_vo_kitti01").string() +
                             " --frames 8 --threads 2 --json --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(JsonField(r.output, "frames"), 8.0);
  EXPECT_EQ(JsonField(r.output, "lost_frames"), 0.0);
  EXPECT_LT(JsonField(r.output, "drift_percent"), 2.2);
  EXPECT_LT(JsonField(r.output, "max_rotation_error_deg"), 0.5);  // measured 0.19 deg
  std::ifstream fom(dir / "fom.jsonl");
  std::string line;
  size_t lines = 0;
  while (std::getline(fom, line)) {
    const size_t window = line.find("\"window\": {");
    ASSERT_NE(window, std::string::npos) << line;
    const std::string merit = line.substr(window);
    if (lines++ == 0) continue;  // the first frame has nothing to adjust
    EXPECT_GT(JsonField(merit, "observations"), 100.0) << line;  // measured 120-535 (2-5 poses)
    EXPECT_LT(JsonField(merit, "cost"), JsonField(merit, "initial_cost")) << line;
  }
  EXPECT_EQ(lines, 8u);
}

TEST(CliRun, BadFilesAndOptionsAreNamed) {
  const auto dir = voxfuse::test::ScratchDir("cli_run_bad");
  const fs::path bad = dir / "bad.yaml";
  std::ofstream(bad) << "pipeline: Bad\nstages:\n  - name: disparity\n    implementation: stereo_depth\n"
                        "    parameters: {max_depth_m: far}\n";
  // the clip is checked after the file, so an empty folder is enough here
  RunResult r = RunCli("run " + bad.string() + " --kitti " + dir.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("bad.yaml"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("max_depth_m"), std::string::npos) << r.output;
  r = RunCli("run " + (dir / "none.yaml").string() + " --kitti " + dir.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("none.yaml"), std::string::npos) << r.output;
  r = RunCli("run Nope --kitti " + dir.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("Nope"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("EstimationFromStereo"), std::string::npos) << r.output;  // the shipped ones are listed
  EXPECT_NE(r.output.find("AdjustmentFromStereo"), std::string::npos) << r.output;
  r = RunCli("run " + (kPipelines / "SdfTrackingFromStereo.yaml").string() + " --kitti " + dir.string() +
             " --set nodot --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("SECTION.KEY=VALUE"), std::string::npos) << r.output;
}

}  // namespace
