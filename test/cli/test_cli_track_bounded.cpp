// voxfuse track --keep-radius: the map written after tracking a simulated terrain drive holds only the
// surroundings of the last pose, is smaller than the unbounded map, and tracking stays as accurate.
#include <test_data.hpp>

#include <gtest/gtest.h>

#include "cli_run.hpp"

#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <unistd.h>

namespace {

namespace fs = std::filesystem;
using voxfuse::test::JsonField;
using voxfuse::test::RunCli;
using voxfuse::test::RunResult;

/// The 3 numbers of "key": [x, y, z] in a one-line JSON object.
std::array<double, 3> JsonVector(const std::string& json, const std::string& key) {
  std::smatch m;
  const std::string number = "([-0-9.eE+]+)";
  if (!std::regex_search(json, m, std::regex("\"" + key + "\": \\[" + number + ", " + number + ", " + number + "\\]"))) {
    ADD_FAILURE() << "no vector " << key << " in " << json;
    return {0, 0, 0};
  }
  return {std::stod(m[1]), std::stod(m[2]), std::stod(m[3])};
}

/// Position of the last row of a TUM trajectory ("t x y z qx qy qz qw").
std::array<double, 3> LastPosition(const fs::path& file) {
  std::ifstream in(file);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') last = line;
  std::istringstream row(last);
  double t = 0;
  std::array<double, 3> p{};
  row >> t >> p[0] >> p[1] >> p[2];
  return p;
}

TEST(CliTrackBounded, KeepsOnlyTheSurroundingsOfTheLastPose) {
  const fs::path dir = voxfuse::test::ScratchDir("cli_track_bounded_" + std::to_string(::getpid()));
  // 8 lidar scans 2 m apart along x (x from -7 to 7 m, short of the wall at x = 8 m, which the sensor would
  // cross) over the 40 x 40 m terrain scene, ground-truth poses in poses.txt.
  RunResult r = RunCli("simulate terrain --seed 2 --frames 8 --noise 0.01 --out " + (dir / "log").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string common =
      "track --json --kitti " + (dir / "log").string() + " --voxel 0.2 --trunc 0.6 --threads 2 --out ";
  const RunResult full = RunCli(common + (dir / "full").string());
  ASSERT_EQ(full.exit_code, 0) << full.output;
  const double radius = 12.0;
  const RunResult bounded = RunCli(common + (dir / "bounded").string() + " --keep-radius " + std::to_string(radius));
  ASSERT_EQ(bounded.exit_code, 0) << bounded.output;

  EXPECT_EQ(JsonField(bounded.output, "lost_frames"), 0);
  EXPECT_GT(JsonField(bounded.output, "evicted_leaves"), 0);
  EXPECT_EQ(JsonField(full.output, "evicted_leaves"), 0);
  // Less than half the voxels; the memory falls less (2.9 vs 4.0 MB measured): the internal nodes the sphere
  // reaches (most of this small scene's) stay.
  EXPECT_LT(JsonField(bounded.output, "active_voxels"), 0.5 * JsonField(full.output, "active_voxels"));
  EXPECT_LT(JsonField(bounded.output, "map_bytes"), 0.85 * JsonField(full.output, "map_bytes"));
  // Tracking against the local map is as good as against the whole one: the same scans, within 2 cm of its ATE.
  EXPECT_LT(JsonField(bounded.output, "ate_rmse_m"), JsonField(full.output, "ate_rmse_m") + 0.02);

  // Every voxel of the bounded map lies in a kept leaf, whose nearest point is within the radius of the last pose:
  // the voxel is within radius + the leaf's diagonal (8 voxels * sqrt(3)) of it, per axis too.
  const std::array<double, 3> last = LastPosition(dir / "bounded" / "trajectory.txt");
  const RunResult info = RunCli("info --json " + (dir / "bounded" / "map.vdb").string());
  ASSERT_EQ(info.exit_code, 0) << info.output;
  const std::array<double, 3> lo = JsonVector(info.output, "bbox_min_m"), hi = JsonVector(info.output, "bbox_max_m");
  const double reach = radius + 8 * 0.2 * std::sqrt(3.0);
  for (int a = 0; a < 3; ++a) {
    EXPECT_GE(lo[a], last[a] - reach) << "axis " << a;
    EXPECT_LE(hi[a], last[a] + reach) << "axis " << a;
  }
  // The unbounded map reaches back to the start of the drive (x = -7 m) and the terrain's edge behind it.
  const RunResult full_info = RunCli("info --json " + (dir / "full" / "map.vdb").string());
  ASSERT_EQ(full_info.exit_code, 0) << full_info.output;
  EXPECT_LT(JsonVector(full_info.output, "bbox_min_m")[0], last[0] - reach - 5.0);
  fs::remove_all(dir);
}

TEST(CliTrackBounded, BadKeepRadiusIsNamed) {
  for (const char* value : {"-1", "nan", "inf", "ten"}) {
    const RunResult r =
        RunCli(std::string("track --kitti /nonexistent --out /tmp/voxfuse_never --keep-radius ") + value);
    EXPECT_EQ(r.exit_code, 2) << value << ": " << r.output;
    EXPECT_NE(r.output.find("--keep-radius"), std::string::npos) << value << ": " << r.output;
  }
  EXPECT_FALSE(fs::exists("/tmp/voxfuse_never"));
}

TEST(CliTrackBounded, HelpDescribesTheOption) {
  const RunResult r = RunCli("track --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--keep-radius"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("EvictBeyondRadius"), std::string::npos) << r.output;
}

}  // namespace
