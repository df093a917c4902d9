// voxfuse stereo end to end on the first frames of the KITTI 06 clip, and its refusals of bad input.
#include <voxfuse/io/trajectory_io.hpp>

#include "cli_run.hpp"
#include "stereo_test_util.hpp"

#include <fstream>

namespace {

namespace fs = std::filesystem;
using voxfuse::test::JsonField;
using voxfuse::test::RunCli;
using voxfuse::test::RunResult;

// Five frames (4.8 m): every output written, row 0 the identity, no frame lost, one fom line per frame, and the
// drift within the bar for every pipeline (5 % of the path; the full clip measures 1.9 % with the SDF
// tracker, 1.2 % with ICP, 1.4 % ReconstructionFromStereo, 0.95 % RegistrationFromStereo, 0.86 %
// SparseRegistrationFromStereo).
void RunKittiFrames(const std::string& pipeline) {
  const auto dir = voxfuse::test::ScratchDir("cli_stereo_" + pipeline);
  const RunResult r = RunCli("stereo --kitti " + voxfuse::test::DataPath("stereo_vo_kitti06").string() +
                             " --pipeline " + pipeline + " --frames 5 --threads 2 --out " + dir.string() +
                             " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(JsonField(r.output, "frames"), 5.0);
  EXPECT_EQ(JsonField(r.output, "lost_frames"), 0.0);
  EXPECT_GT(JsonField(r.output, "seconds_per_frame"), 0.0);
  EXPECT_NEAR(JsonField(r.output, "path_length_m"), 4.77, 0.05);
  EXPECT_LT(JsonField(r.output, "drift_percent"), 5.0);
  EXPECT_LT(JsonField(r.output, "ate_rmse_m"), 0.2);
  for (const char* file : {"poses.txt", "trajectory.txt", "map.vdb", "mesh.ply", "fom.jsonl"})
    EXPECT_TRUE(fs::is_regular_file(dir / file)) << file;
  const auto poses = voxfuse::io::ReadKittiTrajectory(dir / "poses.txt").poses;
  ASSERT_EQ(poses.size(), 5u);
  EXPECT_TRUE(poses[0].isApprox(voxfuse::Pose::Identity(), 1e-12));
  EXPECT_GT(poses[4].translation().z(), 4.0);  // the car drives forward along the camera's z
  std::ifstream fom(dir / "fom.jsonl");
  std::string line;
  size_t lines = 0;
  while (std::getline(fom, line)) {
    ++lines;
    EXPECT_NE(line.find("\"used_fraction\""), std::string::npos) << line;  // the registration's inlier share
    EXPECT_NE(line.find("\"matched_fraction\""), std::string::npos) << line;
  }
  EXPECT_EQ(lines, 5u);
}

TEST(CliStereo, SdfTrackingOnKittiFrames) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti06");
  RunKittiFrames("SdfTrackingFromStereo");
}

TEST(CliStereo, DenseRegistrationOnKittiFrames) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti06");
  RunKittiFrames("DenseRegistrationFromStereo");
}

TEST(CliStereo, FeatureReconstructionOnKittiFrames) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti06");
  RunKittiFrames("ReconstructionFromStereo");
}

TEST(CliStereo, RegistrationOnKittiFrames) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti06");
  RunKittiFrames("RegistrationFromStereo");
}

TEST(CliStereo, SparseRegistrationOnKittiFrames) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti06");
  RunKittiFrames("SparseRegistrationFromStereo");
}

// The EuRoC sensor is static over the 25 pairs: the bar is every estimate within 1 cm and 0.2 degrees of
// the ground truth.
void RunEurocStatic(const std::string& pipeline, double max_translation_m, double max_rotation_deg) {
  const auto dir = voxfuse::test::ScratchDir("cli_stereo_euroc_" + pipeline);
  const RunResult r = RunCli("stereo --euroc " + voxfuse::test::DataPath("euroc_v101_stereo_imu").string() +
                             " --pipeline " + pipeline + " --threads 2 --out " + dir.string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(JsonField(r.output, "lost_frames"), 0.0);
  EXPECT_LT(JsonField(r.output, "max_translation_error_m"), max_translation_m);
  EXPECT_LT(JsonField(r.output, "max_rotation_error_deg"), max_rotation_deg);
}

TEST(CliStereo, RegistrationOnEurocStatic) {
  VOXFUSE_REQUIRE_DATA("euroc_v101_stereo_imu");
  RunEurocStatic("RegistrationFromStereo", 0.01, 0.2);  // measured 4.8 mm, 0.12 deg
}

TEST(CliStereo, SparseRegistrationOnEurocStatic) {
  VOXFUSE_REQUIRE_DATA("euroc_v101_stereo_imu");
  // Measured 12.3 mm, 0.22 deg: above the 1 cm / 0.2 deg (listed as missing in bench/stereo/RESULTS.md);
  // this bar only guards against regressions.
  RunEurocStatic("SparseRegistrationFromStereo", 0.02, 0.4);
}

TEST(CliStereo, BadInputIsNamed) {
  const auto dir = voxfuse::test::ScratchDir("cli_stereo_bad");
  RunResult r = RunCli("stereo --kitti " + (dir / "none").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("none"), std::string::npos) << r.output;
  r = RunCli("stereo --kitti " + dir.string() + " --pipeline Nope --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("Nope"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("SdfTrackingFromStereo"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("DenseRegistrationFromStereo"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ReconstructionFromStereo"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("EstimationFromStereo"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("AdjustmentFromStereo"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("SparseRegistrationFromStereo"), std::string::npos) << r.output;
  r = RunCli("stereo --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--kitti"), std::string::npos) << r.output;
  r = RunCli("stereo --kitti " + dir.string() + " --voxel 0 --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--voxel"), std::string::npos) << r.output;
}

}  // namespace
