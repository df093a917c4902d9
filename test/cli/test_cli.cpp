// The voxfuse executable end to end: exit codes, error messages, --json output of demo, simulate and info.
#include <test_data.hpp>

#include <gtest/gtest.h>

#include "cli_run.hpp"

#include <array>
#include <cstdio>
#include <fstream>
#include <regex>
#include <string>

namespace {

using voxfuse::test::JsonField;
using voxfuse::test::RunCli;
using voxfuse::test::RunResult;

TEST(Cli, HelpForEverySubcommand) {
  const RunResult top = RunCli("--help");
  EXPECT_EQ(top.exit_code, 0);
  for (const char* command : {"demo", "simulate", "info", "fuse", "track", "register", "eval-traj", "detect", "dem"}) {
    if (top.output.find(std::string("  ") + command + " ") == std::string::npos) continue;  // module not built
    const RunResult help = RunCli(std::string(command) + " --help");
    EXPECT_EQ(help.exit_code, 0) << command;
    EXPECT_NE(help.output.find("usage: voxfuse " + std::string(command)), std::string::npos) << help.output;
  }
}

TEST(Cli, BadArgumentsExitNonZeroWithAReason) {
  RunResult r = RunCli("no-such-command");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown command 'no-such-command'"), std::string::npos);
  r = RunCli("demo --voxel -1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--voxel must be positive"), std::string::npos) << r.output;
  r = RunCli("demo --rows two");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("expects an integer"), std::string::npos) << r.output;
  r = RunCli("demo --no-such-option 1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown option --no-such-option"), std::string::npos) << r.output;
  r = RunCli("simulate castle --out /tmp/voxfuse_never");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown scene 'castle'"), std::string::npos) << r.output;
  // An absurd thread count is refused before any work, for every command (it used to crash inside libgomp).
  for (const char* command :
       {"demo", "fuse --depth-log /nonexistent --out /tmp/voxfuse_never", "register --source a.ply --target b.ply",
        "track --depth-log /nonexistent", "dem --cloud a.ply --cell 1 --out /tmp/voxfuse_never"}) {
    r = RunCli(std::string(command) + " --threads 100000");
    EXPECT_EQ(r.exit_code, 2) << command << ": " << r.output;
    EXPECT_NE(r.output.find("--threads must be in 0..1024"), std::string::npos) << command << ": " << r.output;
  }
  // Bad output folders fail before the work (they used to fail only after the whole fusion).
  const auto dir = voxfuse::test::ScratchDir("cli_bad_out");
  std::ofstream(dir / "a_file") << "x";
  const std::string log = voxfuse::test::DataPath("sevenscenes_tsdf_fusion").string();
  r = RunCli("fuse --depth-log " + log + " --voxel 0.02 --out " + (dir / "a_file").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("is a file, not a folder"), std::string::npos) << r.output;
  r = RunCli("fuse --depth-log " + log + " --voxel 0.02 --out /proc/voxfuse_never");  // not writable, even by root
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("/proc/voxfuse_never: cannot create the output folder"), std::string::npos) << r.output;
  // dem's georeference and class flags are range-checked.
  r = RunCli("dem --las a.las --cell 1 --epsg -1 --out " + (dir / "dem").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--epsg must be an EPSG code"), std::string::npos) << r.output;
  r = RunCli("dem --las a.las --cell 1 --class 999 --out " + (dir / "dem").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--class must be an ASPRS class in 0..255"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "dem"));  // nothing written for a rejected command
}

TEST(Cli, EvalTrajRefusesTrajectoriesThatBarelyOverlap) {
  const auto dir = voxfuse::test::ScratchDir("cli_eval_traj");
  auto write_kitti = [&](const std::string& name, int rows) {
    std::ofstream out(dir / name);
    for (int i = 0; i < rows; ++i) out << "1 0 0 " << 0.1 * i << " 0 1 0 0 0 0 1 0\n";
    return (dir / name).string();
  };
  const std::string est = write_kitti("est.txt", 150), gt3 = write_kitti("gt3.txt", 3);
  const std::string gt150 = write_kitti("gt150.txt", 150);
  RunResult r = RunCli("eval-traj --est " + est + " --gt " + gt3);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("only 3 of its 150 poses"), std::string::npos) << r.output;
  r = RunCli("eval-traj --est " + est + " --gt " + gt150 + " --delta 150");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--delta 150 must be smaller than the 150 compared poses"), std::string::npos) << r.output;
  r = RunCli("eval-traj --json --est " + est + " --gt " + gt150 + " --delta 149");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NEAR(JsonField(r.output, "ate_rmse_m"), 0.0, 1e-9);  // identical trajectories
}

TEST(Cli, FuseCountsFramesWithoutAPoseAndRefusesAnEmptyLog) {
  namespace fs = std::filesystem;
  const auto dir = voxfuse::test::ScratchDir("cli_fuse_nan_pose");
  const fs::path src = voxfuse::test::DataPath("sevenscenes_tsdf_fusion");
  fs::create_directories(dir / "log" / "frames");
  fs::copy_file(src / "camera-intrinsics.txt", dir / "log" / "camera-intrinsics.txt",
                fs::copy_options::overwrite_existing);
  for (const char* f : {"frame-000000", "frame-000001", "frame-000002"}) {
    fs::copy_file(src / "frames" / (std::string(f) + ".depth.png"),
                  dir / "log" / "frames" / (std::string(f) + ".depth.png"), fs::copy_options::overwrite_existing);
    fs::copy_file(src / "frames" / (std::string(f) + ".pose.txt"),
                  dir / "log" / "frames" / (std::string(f) + ".pose.txt"), fs::copy_options::overwrite_existing);
  }
  std::ofstream(dir / "log" / "frames" / "frame-000001.pose.txt") << "nan 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  RunResult r =
      RunCli("fuse --json --voxel 0.04 --depth-log " + (dir / "log").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("skipped 1 frame(s) without a pose"), std::string::npos) << r.output;
  EXPECT_EQ(JsonField(r.output, "frames"), 2);
  EXPECT_EQ(JsonField(r.output, "frames_without_pose"), 1);

  // A KITTI log whose only scan is empty: an error, and no map.
  fs::create_directories(dir / "kitti" / "velodyne");
  std::ofstream(dir / "kitti" / "velodyne" / "000000.bin", std::ios::binary).flush();
  std::ofstream(dir / "kitti" / "poses.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n";
  r = RunCli("fuse --voxel 0.1 --kitti " + (dir / "kitti").string() + " --out " + (dir / "kitti_out").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("no valid measurement"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "kitti_out" / "map.vdb"));
}

TEST(Cli, InfoNamesMissingAndForeignFiles) {
  const auto dir = voxfuse::test::ScratchDir("cli_info");
  RunResult r = RunCli("info " + (dir / "missing.vdb").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("missing.vdb"), std::string::npos) << r.output;
  std::ofstream(dir / "notes.vdb") << "this is a text file, not a map\n";
  r = RunCli("info " + (dir / "notes.vdb").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("notes.vdb"), std::string::npos) << r.output;
}

// The demo's acceptance bar: the fused mesh lies within half a voxel of the true surface on average.
TEST(Cli, DemoMeetsItsSurfaceErrorBarAndWritesItsFiles) {
  const auto dir = voxfuse::test::ScratchDir("cli_demo");
  const RunResult r = RunCli("demo --json --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const double voxel = JsonField(r.output, "voxel_size_m");
  EXPECT_LE(JsonField(r.output, "mean_surface_error_m"), 0.5 * voxel);
  EXPECT_LE(JsonField(r.output, "p95_surface_error_m"), 1.0 * voxel);
  EXPECT_GE(JsonField(r.output, "frames"), 9);
  EXPECT_GT(JsonField(r.output, "active_voxels"), 10000);
  for (const char* file : {"map.vdb", "mesh.ply", "preview.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / file)) << file;
  // The demo goes on to find the oil filters: the bar for a found part is 1 cm and 2 degrees.
  EXPECT_NE(r.output.find("\"filters_found\": true"), std::string::npos) << r.output;
  EXPECT_LE(JsonField(r.output, "filters_translation_error_m"), 0.01) << r.output;
  EXPECT_LE(JsonField(r.output, "filters_rotation_error_deg"), 2.0) << r.output;

  const RunResult info = RunCli("info --json " + (dir / "map.vdb").string());
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_DOUBLE_EQ(JsonField(info.output, "voxel_size_m"), voxel);
  EXPECT_EQ(JsonField(info.output, "active_voxels"), JsonField(r.output, "active_voxels"));
}

TEST(Cli, SimulateWritesAReadableLogWithGroundTruth) {
  const auto dir = voxfuse::test::ScratchDir("cli_simulate");
  const RunResult r = RunCli("simulate engine --seed 4 --frames 9 --json --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(JsonField(r.output, "frames"), 9);
  EXPECT_TRUE(std::filesystem::exists(dir / "camera-intrinsics.txt"));
  EXPECT_TRUE(std::filesystem::exists(dir / "frames" / "frame-000008.depth.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "frames" / "frame-000008.pose.txt"));
  std::ifstream parts(dir / "parts.json");
  const std::string json((std::istreambuf_iterator<char>(parts)), std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"oil_filter_triplet\""), std::string::npos);
  EXPECT_NE(json.find("\"T_world_part\": [["), std::string::npos);
}

}  // namespace

namespace {

// bun.conf (see stanford_bunny_scans/SOURCE.md): bun045's translation in the frame of bun000 (the identity).
TEST(Cli, RegisterGlobalAlignsBunnyScansWithoutAnInitialPose) {
  VOXFUSE_REQUIRE_DATA("stanford_bunny_scans/bun045.ply");
  const auto dir = voxfuse::test::DataPath("stanford_bunny_scans");
  const RunResult r = RunCli("register --method global --resolution 0.002 --json --source " +
                             (dir / "bun045.ply").string() + " --target " + (dir / "bun000.ply").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::smatch m;
  const std::string number = "(-?[0-9.eE+-]+)";
  ASSERT_TRUE(std::regex_search(
      r.output, m,
      std::regex("\"T_target_source\": \\[\\[[^,]+, [^,]+, [^,]+, " + number + "\\], \\[[^,]+, [^,]+, [^,]+, " +
                 number + "\\], \\[[^,]+, [^,]+, [^,]+, " + number + "\\]")))
      << r.output;
  // Global registration refined by ICP lands within 2 mm of the scanner's alignment (the bar).
  EXPECT_NEAR(std::stod(m[1]), -0.0520211, 0.002);
  EXPECT_NEAR(std::stod(m[2]), -0.000383981, 0.002);
  EXPECT_NEAR(std::stod(m[3]), -0.0109223, 0.002);
}

}  // namespace

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

namespace {

// `voxfuse register` with no flag but the clouds: ICP distances derived from the clouds (issue 16).

/// The 4x4 T_target_source of a `register --json` output.
Eigen::Matrix4d JsonPose(const std::string& json) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  const size_t at = json.find("\"T_target_source\": [[");
  if (at == std::string::npos) {
    ADD_FAILURE() << "no T_target_source in " << json;
    return T;
  }
  std::string rows = json.substr(at + 21, json.find("]]", at) - at - 21);
  for (char& ch : rows)
    if (ch == '[' || ch == ']' || ch == ',') ch = ' ';
  std::istringstream in(rows);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) in >> T(r, c);
  return T;
}

/// T_world_scan of a bun.conf "bmesh" line (SOURCE.md: q = (qx, qy, qz, qw), p_world = R(q)^T p + t).
Eigen::Matrix4d BunnyWorldPose(const std::string& scan) {
  std::ifstream in(voxfuse::test::DataPath("stanford_bunny_scans/bun.conf"));
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string kind, file;
    double t[3], q[4];
    if (!(s >> kind >> file >> t[0] >> t[1] >> t[2] >> q[0] >> q[1] >> q[2] >> q[3])) continue;
    if (kind != "bmesh" || file != scan + ".ply") continue;
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.block<3, 3>(0, 0) = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix().transpose();
    T.block<3, 1>(0, 3) = Eigen::Vector3d(t[0], t[1], t[2]);
    return T;
  }
  ADD_FAILURE() << "no bmesh line for " << scan;
  return Eigen::Matrix4d::Identity();
}

/// Translation [m] and rotation [deg] between two poses. The rotations go through unit quaternions: a matrix
/// printed to 6 decimals (relative.txt) is orthonormal only to ~1e-6, which the trace formula would turn into
/// ~0.1 degree.
std::pair<double, double> PoseError(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
  const Eigen::Quaterniond qa = Eigen::Quaterniond(Eigen::Matrix3d(a.block<3, 3>(0, 0))).normalized();
  const Eigen::Quaterniond qb = Eigen::Quaterniond(Eigen::Matrix3d(b.block<3, 3>(0, 0))).normalized();
  return {(a.block<3, 1>(0, 3) - b.block<3, 1>(0, 3)).norm(), qa.angularDistance(qb) * 180.0 / M_PI};
}

void CheckDefaultRegistration(const std::string& name, const std::string& source, const std::string& target,
                              const Eigen::Matrix4d& truth, double max_translation_m, double max_rotation_deg) {
  const RunResult r = RunCli("register --json --source " + source + " --target " + target);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The derived values are printed: the scale measures and every distance that was left unset.
  EXPECT_NE(r.output.find("\"derived\": {"), std::string::npos) << r.output;
  EXPECT_GT(JsonField(r.output, "sampling_radius_m"), 0.0);
  EXPECT_GT(JsonField(r.output, "extent_m"), 0.0);
  const double final_m = JsonField(r.output, "final_correspondence_distance_m");
  EXPECT_GT(final_m, 0.0);
  EXPECT_GE(JsonField(r.output, "max_correspondence_distance_m"), final_m);
  EXPECT_GT(JsonField(r.output, "normal_radius_m"), 0.0);
  const auto [et, er] = PoseError(JsonPose(r.output), truth);
  ::testing::Test::RecordProperty(name + "_translation_error_mm", std::to_string(et * 1000.0));
  ::testing::Test::RecordProperty(name + "_rotation_error_deg", std::to_string(er));
  EXPECT_LT(et, max_translation_m) << r.output;
  EXPECT_LT(er, max_rotation_deg) << r.output;
}

TEST(Cli, RegisterWithDerivedDefaultsAlignsBunnyScansFromIdentity) {
  VOXFUSE_REQUIRE_DATA("stanford_bunny_scans/bun.conf");
  const auto dir = voxfuse::test::DataPath("stanford_bunny_scans");
  for (const std::string scan : {"bun045", "bun315"}) {
    SCOPED_TRACE(scan);
    // The bar: 1 mm and 0.5 degree from bun.conf's alignment.
    CheckDefaultRegistration(scan, (dir / (scan + ".ply")).string(), (dir / "bun000.ply").string(),
                             BunnyWorldPose("bun000").inverse() * BunnyWorldPose(scan), 0.001, 0.5);
  }
}

TEST(Cli, RegisterWithDerivedDefaultsAlignsTheLidarPair) {
  VOXFUSE_REQUIRE_DATA("lidar_pair_fast_gicp/relative.txt");
  const auto dir = voxfuse::test::DataPath("lidar_pair_fast_gicp");
  std::ifstream in(dir / "relative.txt");
  Eigen::Matrix4d reference;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) in >> reference(r, c);
  ASSERT_TRUE(in) << "relative.txt";
  // The bar against the (GICP-derived) reference: 2 cm and 0.2 degree.
  CheckDefaultRegistration("lidar", (dir / "251371071.pcd").string(), (dir / "251370668.pcd").string(), reference, 0.02,
                           0.2);
}

}  // namespace
