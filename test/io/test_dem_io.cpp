// DEM files: GeoTIFF read back by hand and by gdalinfo, 16-bit PNG with its scale, hillshade, lossless map files.
#include <voxfuse/core/error.hpp>
#include <voxfuse/fusion/elevation_grids.hpp>
#include <voxfuse/fusion/elevation_integration.hpp>
#include <voxfuse/io/dem_io.hpp>
#include <voxfuse/io/image_io.hpp>

#include <test_data.hpp>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <regex>

namespace voxfuse {
namespace {

/// Plane z = 1400 + 0.1 x' - 0.05 y' over a 30 x 20 m patch at UTM-like coordinates, one point per 1 m cell
/// centre, with a hole (unobserved cells) in the middle.
ElevationMap GeoreferencedPlane(const Eigen::Vector3d& corner) {
  ElevationMapConfig mc;
  mc.cell_size_m = 1.0;
  ElevationMap map(mc);
  PointCloud cloud;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 20; ++j) {
      if (i >= 10 && i < 13 && j >= 5 && j < 8) continue;
      const double x = i + 0.5, y = j + 0.5;
      cloud.points.push_back(corner + Eigen::Vector3d(x, y, 1400.0 + 0.1 * x - 0.05 * y));
    }
  IntegrateCloud(map, cloud, Pose::Identity(), 0.0);
  return map;
}

std::string RunCommand(const std::string& command) {
  std::array<char, 4096> buffer{};
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  if (!pipe) return out;
  while (fgets(buffer.data(), buffer.size(), pipe.get())) out += buffer.data();
  return out;
}

TEST(GeoTiff, WritesGeoreferencedFloatBandsReadBackExactly) {
  const Eigen::Vector3d corner(2445180.0, 604300.0, 0.0);
  const ElevationMap map = GeoreferencedPlane(corner);
  const io::DemRaster dem = io::DemRasterFromGrids(ElevationMapToGrids(map), 32610);
  EXPECT_EQ(dem.observed_cells, 600u - 9u);
  const auto dir = test::ScratchDir("dem_geotiff");
  io::WriteDemGeoTiff(dir / "dem.tif", dem);
  const io::GeoRaster back = io::ReadGeoTiff(dir / "dem.tif");
  ASSERT_EQ(back.width, 30);
  ASSERT_EQ(back.height, 20);
  ASSERT_EQ(back.bands.size(), 2u);
  EXPECT_EQ(back.top_left_x, corner.x());         // west edge of column 0
  EXPECT_EQ(back.top_left_y, corner.y() + 20.0);  // north edge of row 0
  EXPECT_EQ(back.pixel_size_x, 1.0);
  EXPECT_EQ(back.epsg, 32610);
  EXPECT_EQ(back.nodata, -9999.0f);
  for (int row = 0; row < 20; ++row)
    for (int col = 0; col < 30; ++col) {
      const float z = back.bands[0][row * 30 + col];
      const int j = 19 - row;  // row 0 is north
      if (col >= 10 && col < 13 && j >= 5 && j < 8) {
        EXPECT_EQ(z, -9999.0f);
        continue;
      }
      // float32 at 1400 m resolves ~0.1 mm
      EXPECT_NEAR(z, 1400.0 + 0.1 * (col + 0.5) - 0.05 * (j + 0.5), 2e-4) << col << "," << row;
      EXPECT_EQ(back.bands[1][row * 30 + col], 0.0f);  // one point per cell: zero sample variance
    }
  const auto keys = io::ReadGeoKeys(dir / "dem.tif");
  ASSERT_GE(keys.size(), 4u);
  bool pixel_is_area = false, projected = false;
  for (size_t k = 4; k + 3 < keys.size(); k += 4) {
    pixel_is_area |= keys[k] == 1025 && keys[k + 3] == 1;
    projected |= keys[k] == 1024 && keys[k + 3] == 1;
  }
  EXPECT_TRUE(pixel_is_area);
  EXPECT_TRUE(projected);
}

TEST(GeoTiff, GdalinfoAgreesWithTheRaster) {
  if (RunCommand("command -v gdalinfo").empty()) GTEST_SKIP() << "gdalinfo not installed (apt install gdal-bin)";
  const Eigen::Vector3d corner(2445180.0, 604300.0, 0.0);
  const io::DemRaster dem = io::DemRasterFromGrids(ElevationMapToGrids(GeoreferencedPlane(corner)));
  const auto dir = test::ScratchDir("dem_gdalinfo");
  io::WriteDemGeoTiff(dir / "dem.tif", dem);
  const std::string info = RunCommand("gdalinfo -stats " + (dir / "dem.tif").string() + " 2>&1");
  EXPECT_NE(info.find("Size is 30, 20"), std::string::npos) << info;
  EXPECT_NE(info.find("Origin = (2445180.000000000000000,604320.000000000000000)"), std::string::npos) << info;
  EXPECT_NE(info.find("Pixel Size = (1.000000000000000,-1.000000000000000)"), std::string::npos) << info;
  EXPECT_NE(info.find("NoData Value=-9999"), std::string::npos) << info;
  EXPECT_NE(info.find("Type=Float32"), std::string::npos) << info;
  EXPECT_NE(info.find("Band 2"), std::string::npos) << info;
  // Statistics over observed cells only: min at (0.5, 19.5), max at (29.5, 0.5) of the plane.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(info, m, std::regex("Minimum=([0-9.]+), Maximum=([0-9.]+)"))) << info;
  EXPECT_NEAR(std::stod(m[1]), 1400.0 + 0.05 - 0.975, 1e-3);
  EXPECT_NEAR(std::stod(m[2]), 1400.0 + 2.95 - 0.025, 1e-3);
}

TEST(DemPng, SixteenBitValuesDecodeWithTheSidecarScale) {
  const ElevationMap map = GeoreferencedPlane({500000.0, 4000000.0, 0.0});
  const io::DemRaster dem = io::DemRasterFromGrids(ElevationMapToGrids(map));
  const auto dir = test::ScratchDir("dem_png");
  io::WriteDemPng16(dir / "dem.png", dem);
  std::ifstream json_file(dir / "dem.png.json");
  const std::string json((std::istreambuf_iterator<char>(json_file)), std::istreambuf_iterator<char>());
  std::smatch m;
  ASSERT_TRUE(std::regex_search(json, m, std::regex("\"scale\": ([0-9.eE+-]+), \"offset\": ([0-9.eE+-]+)"))) << json;
  const double scale = std::stod(m[1]), offset = std::stod(m[2]);
  EXPECT_DOUBLE_EQ(scale, 0.001);  // a 4 m range fits millimetre steps
  // Read back as "depth" with scale 1: value in counts.
  const DepthImage counts = io::ReadDepthPng(dir / "dem.png", 1.0);
  ASSERT_EQ(counts.width, 30);
  for (int row = 0; row < 20; ++row)
    for (int col = 0; col < 30; ++col) {
      const float z = dem.raster.bands[0][row * 30 + col];
      const float v = counts(col, row);
      if (z == dem.raster.nodata) {
        EXPECT_EQ(v, 0.0f);
      } else {
        EXPECT_NEAR(offset + v * scale, z, 0.5 * scale + 1e-4);  // quantisation half-step (+ float32 of z)
      }
    }
  io::WriteHillshadePng(dir / "hillshade.png", dem);
  const RgbImage shade = io::ReadRgb(dir / "hillshade.png");
  EXPECT_EQ(shade.width, 30);
  EXPECT_EQ(shade.At(11, 19 - 6)[0], 0);  // a hole cell stays black
  EXPECT_GT(shade.At(0, 0)[0] + shade.At(0, 0)[1], 0);
}

TEST(DemMapFile, SaveLoadIsLosslessAndBadFilesThrow) {
  const ElevationMap map = GeoreferencedPlane({2445180.123, 604300.456, 0.0});
  const auto dir = test::ScratchDir("dem_vdb");
  io::SaveElevationGrids(ElevationMapToGrids(map), dir / "map.vdb");
  const ElevationMap back = ElevationMapFromGrids(io::LoadElevationGrids(dir / "map.vdb"));
  EXPECT_EQ(back.origin_world(), map.origin_world());
  ASSERT_EQ(back.size(), map.size());
  for (size_t q = 0; q < map.size(); ++q) {
    const ElevationCell* c = back.Find(map.keys()[q]);
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(std::memcmp(c, &map.cells()[q], sizeof(ElevationCell)), 0);
  }
  EXPECT_THROW(io::LoadElevationGrids(dir / "missing.vdb"), Error);
  std::ofstream(dir / "junk.vdb") << "not a vdb";
  EXPECT_THROW(io::LoadElevationGrids(dir / "junk.vdb"), Error);
  std::ofstream(dir / "junk.tif") << "II*";
  EXPECT_THROW(io::ReadGeoTiff(dir / "junk.tif"), Error);
}

}  // namespace
}  // namespace voxfuse
