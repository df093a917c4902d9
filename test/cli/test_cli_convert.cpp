// voxfuse convert end to end on the LAZ/LAS twins of ../shared/data/laz_las_pairs, and voxfuse dem on LAZ.
#include <test_data.hpp>

#include <gtest/gtest.h>

#include "cli_run.hpp"

#include <array>
#include <cstdio>
#include <fstream>
#include <regex>
#include <string>

namespace {

namespace fs = std::filesystem;
using voxfuse::test::JsonField;
using voxfuse::test::RunCli;
using voxfuse::test::RunResult;

std::string Bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// LAZ -> LAS restores the twin byte for byte (same header, VLRs, records and EVLR); LAZ -> PLY -> LAS keeps
// every coordinate to the LAS output's 1 mm quantum.
TEST(CliConvert, LazToLasEqualsTwin) {
  VOXFUSE_REQUIRE_DATA("laz_las_pairs/simple.laz");
  const auto dir = voxfuse::test::ScratchDir("cli_convert");
  const struct {
    const char* name;
    int points;
  } files[] = {{"simple", 1065}, {"1_4_w_evlr", 1000}};
  for (const auto& f : files) {
    const fs::path laz = voxfuse::test::DataPath(std::string("laz_las_pairs/") + f.name + ".laz");
    const fs::path twin = voxfuse::test::DataPath(std::string("laz_las_pairs/") + f.name + ".las");
    const fs::path las = dir / (std::string(f.name) + ".las");
    const RunResult r = RunCli("convert --in " + laz.string() + " --out " + las.string() + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(JsonField(r.output, "points"), f.points);
    EXPECT_EQ(JsonField(r.output, "points_outside_header_bounds"), 0);
    EXPECT_GE(JsonField(r.output, "seconds"), 0.0);
    EXPECT_TRUE(Bytes(las) == Bytes(twin)) << f.name << ": decompressed LAS differs from its twin";

    const fs::path ply = dir / (std::string(f.name) + ".ply");
    const fs::path back = dir / (std::string(f.name) + "_back.las");
    ASSERT_EQ(RunCli("convert --in " + laz.string() + " --out " + ply.string()).exit_code, 0);
    const RunResult p = RunCli("convert --in " + ply.string() + " --out " + back.string() + " --json");
    ASSERT_EQ(p.exit_code, 0) << p.output;
    EXPECT_EQ(JsonField(p.output, "points"), f.points);
    // Bounds survive the double-precision PLY: compare with the LAZ's own report.
    const RunResult direct = RunCli("convert --in " + laz.string() + " --out " + (dir / "x.pcd").string() + " --json");
    const RunResult again = RunCli("convert --in " + back.string() + " --out " + (dir / "y.pcd").string() + " --json");
    for (const char* key : {"bounds_min", "bounds_max"}) {
      std::smatch a, b;
      const std::regex triple(std::string("\"") + key + "\": \\[([-0-9.eE+]+), ([-0-9.eE+]+), ([-0-9.eE+]+)\\]");
      ASSERT_TRUE(std::regex_search(direct.output, a, triple)) << direct.output;
      ASSERT_TRUE(std::regex_search(again.output, b, triple)) << again.output;
      for (int i = 1; i <= 3; ++i) EXPECT_NEAR(std::stod(a[i]), std::stod(b[i]), 0.0005 + 1e-9) << key;
    }
  }
}

TEST(CliConvert, BadInputsExitNonZeroNamingTheFile) {
  VOXFUSE_REQUIRE_DATA("laz_las_pairs/simple.laz");
  const auto dir = voxfuse::test::ScratchDir("cli_convert_bad");
  const fs::path laz = voxfuse::test::DataPath("laz_las_pairs/simple.laz");
  RunResult r = RunCli("convert --in " + laz.string() + " --out " + (dir / "a.laz").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("LAZ output is not supported"), std::string::npos) << r.output;
  r = RunCli("convert --in " + laz.string() + " --out " + (dir / "a.xyz").string());
  EXPECT_EQ(r.exit_code, 2);
  const std::string good = Bytes(laz);
  const fs::path cut = dir / "cut.laz";
  std::ofstream(cut, std::ios::binary) << good.substr(0, good.size() / 2);
  r = RunCli("convert --in " + cut.string() + " --out " + (dir / "b.las").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(cut.string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "b.las"));
}

// voxfuse dem takes a LAZ tile like a LAS tile: the same DEM from both twins.
TEST(CliConvert, DemFromLazMatchesLas) {
  VOXFUSE_REQUIRE_DATA("laz_las_pairs/simple.laz");
  const auto dir = voxfuse::test::ScratchDir("cli_dem_laz");
  const RunResult from_laz = RunCli("dem --las " + voxfuse::test::DataPath("laz_las_pairs/simple.laz").string() +
                                    " --cell 10 --out " + (dir / "laz").string() + " --json");
  const RunResult from_las = RunCli("dem --las " + voxfuse::test::DataPath("laz_las_pairs/simple.las").string() +
                                    " --cell 10 --out " + (dir / "las").string() + " --json");
  ASSERT_EQ(from_laz.exit_code, 0) << from_laz.output;
  ASSERT_EQ(from_las.exit_code, 0) << from_las.output;
  EXPECT_EQ(JsonField(from_laz.output, "points"), 1065);
  for (const char* key : {"cells", "elevation_min", "elevation_max", "width", "height"})
    EXPECT_EQ(JsonField(from_laz.output, key), JsonField(from_las.output, key)) << key;
  EXPECT_TRUE(Bytes(dir / "laz" / "dem.tif") == Bytes(dir / "las" / "dem.tif"));
}

}  // namespace
