#include <voxfuse/io/las.hpp>

#include "io_test_util.hpp"
#include "test_data.hpp"

#include <cstring>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using test::ExpectErrorNaming;

TEST(Las, SimpleLas12Format3) {
  VOXFUSE_REQUIRE_DATA("aerial_lidar_las/simple.las");
  const LasCloud las = ReadLas(test::DataPath("aerial_lidar_las/simple.las"));
  EXPECT_EQ(las.header.version_minor, 2);
  EXPECT_EQ(las.header.point_format, 3);
  EXPECT_EQ(las.header.generating_software, "TerraScan");
  ASSERT_EQ(las.size(), 1065u);  // SOURCE.md
  ASSERT_EQ(las.gps_time.size(), 1065u);
  ASSERT_EQ(las.colors.size(), 1065u);
  // Header min (635619.85, 848899.70, 406.59) floored.
  EXPECT_EQ(las.origin, Eigen::Vector3d(635619, 848899, 406));
  // First record decoded independently (int32 * 0.01): 637012.24 849028.31 431.66, class 1. Scale 0.01: exact to 1e-9.
  EXPECT_LT((las.origin + las.points[0] - Eigen::Vector3d(637012.24, 849028.31, 431.66)).norm(), 1e-9);
  EXPECT_EQ(las.classification[0], 1);
  for (size_t i = 0; i < las.size(); ++i) {
    const Eigen::Vector3d world = las.origin + las.points[i];
    ASSERT_TRUE((world.array() >= las.header.bounds.min().array() - 1e-6).all() &&
                (world.array() <= las.header.bounds.max().array() + 1e-6).all());
  }
  // No georeferencing VLRs: SOURCE.md knows it is US survey feet, the file does not say so.
  EXPECT_FALSE(las.header.horizontal_unit);
  EXPECT_FALSE(las.header.has_wkt);
}

TEST(Las, Las14Format6WithGeoTiffAndWkt) {
  VOXFUSE_REQUIRE_DATA("aerial_lidar_las/file_with_both_wkt_and_geotiff_vlrs.las");
  const LasCloud las = ReadLas(test::DataPath("aerial_lidar_las/file_with_both_wkt_and_geotiff_vlrs.las"));
  EXPECT_EQ(las.header.version_minor, 4);
  EXPECT_EQ(las.header.point_format, 6);
  ASSERT_EQ(las.size(), 25408u);  // legacy count is 0 in this file: the 64-bit count is used
  EXPECT_TRUE(las.header.has_geotiff_keys);
  EXPECT_TRUE(las.header.has_wkt);
  EXPECT_EQ(las.header.epsg, 32104);  // NAD83 / Nebraska (ProjectedCSTypeGeoKey)
  ASSERT_TRUE(las.header.horizontal_unit);
  ASSERT_TRUE(las.header.vertical_unit);
  EXPECT_EQ(las.header.horizontal_unit->name, "US survey foot");  // GeoKey 3076 = 9003
  EXPECT_NEAR(las.header.horizontal_unit->metres_per_unit, 0.3048006096, 1e-10);
  EXPECT_EQ(las.header.vertical_unit->name, "US survey foot");  // GeoKey 4099 = 9003
  EXPECT_TRUE(las.colors.empty());
  EXPECT_EQ(las.gps_time.size(), 25408u);
  // First record: 2445180.75 604324.04 1354.22, class 2 (ground), scale 0.001.
  EXPECT_LT((las.origin + las.points[0] - Eigen::Vector3d(2445180.75, 604324.04, 1354.22)).norm(), 1e-8);
  EXPECT_EQ(las.classification[0], 2);
  size_t ground = 0;
  for (auto c : las.classification) ground += c == 2;
  EXPECT_GT(ground, 0u);
  // Local coordinates are small (tile 60 x 40 ft), so float keeps them to better than 1e-5 ft.
  for (const auto& p : las.points) ASSERT_LT(p.cwiseAbs().maxCoeff(), 100.0);
}

// Minimal LAS writer for synthetic files: header + optional WKT VLR + records of format 0, 1 or 6.
std::string MakeLas(int minor, int format, const std::vector<Eigen::Vector3i>& xyz, const Eigen::Vector3d& scale,
                    const Eigen::Vector3d& offset, const std::string& wkt = "") {
  const int header_size = minor >= 4 ? 375 : 227;
  const int record = format == 0 ? 20 : format == 1 ? 28 : 30;
  std::string vlr;
  if (!wkt.empty()) {
    vlr.assign(54, '\0');
    std::memcpy(&vlr[2], "LASF_Projection", 15);
    const std::uint16_t id = 2112, length = static_cast<std::uint16_t>(wkt.size());
    std::memcpy(&vlr[18], &id, 2);
    std::memcpy(&vlr[20], &length, 2);
    vlr += wkt;
  }
  std::string s(header_size, '\0');
  auto put = [&](size_t at, auto v) { std::memcpy(&s[at], &v, sizeof(v)); };
  std::memcpy(&s[0], "LASF", 4);
  s[24] = 1, s[25] = static_cast<char>(minor);
  put(94, static_cast<std::uint16_t>(header_size));
  put(96, static_cast<std::uint32_t>(header_size + vlr.size()));
  put(100, static_cast<std::uint32_t>(wkt.empty() ? 0 : 1));
  s[104] = static_cast<char>(format);
  put(105, static_cast<std::uint16_t>(record));
  put(107, static_cast<std::uint32_t>(format >= 6 ? 0 : xyz.size()));
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const auto& p : xyz) {
    const Eigen::Vector3d w = p.cast<double>().cwiseProduct(scale) + offset;
    lo = lo.cwiseMin(w), hi = hi.cwiseMax(w);
  }
  for (int a = 0; a < 3; ++a) {
    put(131 + 8 * a, scale[a]);
    put(155 + 8 * a, offset[a]);
    put(179 + 16 * a, hi[a]);
    put(187 + 16 * a, lo[a]);
  }
  if (minor >= 4) put(247, static_cast<std::uint64_t>(xyz.size()));
  s += vlr;
  for (size_t i = 0; i < xyz.size(); ++i) {
    std::string r(record, '\0');
    std::memcpy(&r[0], xyz[i].data(), 12);
    const std::uint16_t intensity = static_cast<std::uint16_t>(100 + i);
    std::memcpy(&r[12], &intensity, 2);
    if (format < 6)
      r[15] = static_cast<char>(0xE0 | (i % 20));  // flag bits above the class must be masked
    else
      r[16] = static_cast<char>(i % 20);
    const double t = 1000.5 + i;
    if (format == 1) std::memcpy(&r[20], &t, 8);
    if (format == 6) std::memcpy(&r[22], &t, 8);
    s += r;
  }
  return s;
}

TEST(Las, MillimetresFarFromOriginAndFields) {
  const auto file = test::ScratchDir("las_far") / "far.las";
  // 3,000 km east, 6,000 km north (UTM-like), scale 1 mm.
  const Eigen::Vector3d scale(0.001, 0.001, 0.001), offset(3.0e6, 6.0e6, 0.0);
  std::vector<Eigen::Vector3i> xyz = {{1, 2, 3}, {1234567, -987654, 4567}, {0, 0, 0}};  // a 2 km tile
  const std::string wkt =
      "COMPD_CS[\"x\",PROJCS[\"UTM\",GEOGCS[\"WGS 84\",UNIT[\"degree\",0.0174532925199433]],"
      "UNIT[\"metre\",1]],VERT_CS[\"NAVD88\",VERT_DATUM[\"v\",2005],UNIT[\"foot\",0.3048]]]";
  test::WriteBytes(file, MakeLas(4, 6, xyz, scale, offset, wkt));
  const LasCloud las = ReadLas(file);
  ASSERT_EQ(las.size(), 3u);
  ASSERT_TRUE(las.header.horizontal_unit && las.header.vertical_unit);
  EXPECT_EQ(las.header.horizontal_unit->name, "metre");  // PROJCS UNIT, not the nested GEOGCS degree
  EXPECT_EQ(las.header.vertical_unit->metres_per_unit, 0.3048);
  for (size_t i = 0; i < xyz.size(); ++i) {
    const Eigen::Vector3d world = xyz[i].cast<double>().cwiseProduct(scale) + offset;
    // As float32 (what downstream clouds use), local coordinates stay within 1 mm of the truth.
    const Eigen::Vector3f local = las.points[i].cast<float>();
    EXPECT_LT((las.origin + local.cast<double>() - world).cwiseAbs().maxCoeff(), 1e-3) << i;
    EXPECT_EQ(las.classification[i], i % 20);
    EXPECT_EQ(las.intensity[i], 100 + i);
    EXPECT_EQ(las.gps_time[i], 1000.5 + i);
  }
  LasReadConfig config;
  config.origin = Eigen::Vector3d(3.0e6, 6.0e6, 0.0);
  EXPECT_EQ(ReadLas(file, config).points[0], Eigen::Vector3d(0.001, 0.002, 0.003));

  const auto legacy = file.parent_path() / "f0.las";
  test::WriteBytes(legacy, MakeLas(2, 0, xyz, scale, offset));
  const LasCloud f0 = ReadLas(legacy);
  EXPECT_TRUE(f0.gps_time.empty());
  EXPECT_EQ(f0.classification[1], 1);  // 0xE1 & 0x1f
}

TEST(Las, MalformedFilesNameFile) {
  const auto dir = test::ScratchDir("las_bad");
  const std::vector<Eigen::Vector3i> xyz(10, Eigen::Vector3i(1, 2, 3));
  const std::string good = MakeLas(2, 1, xyz, Eigen::Vector3d::Constant(0.01), Eigen::Vector3d::Zero());
  ExpectErrorNaming([&] { ReadLas(dir / "none.las"); }, dir / "none.las", "no such");
  test::WriteBytes(dir / "trunc.las", good.substr(0, good.size() - 5));
  ExpectErrorNaming([&] { ReadLas(dir / "trunc.las"); }, dir / "trunc.las", "truncated");
  test::WriteBytes(dir / "header.las", good.substr(0, 100));
  ExpectErrorNaming([&] { ReadLas(dir / "header.las"); }, dir / "header.las", "truncated LAS header");
  std::string laz = good;
  laz[104] = static_cast<char>(laz[104] | 0x80);
  test::WriteBytes(dir / "c.las", laz);
  ExpectErrorNaming([&] { ReadLas(dir / "c.las"); }, dir / "c.las", "LAZ compressed");
  test::WriteBytes(dir / "renamed.laz", good);
  ExpectErrorNaming([&] { ReadLas(dir / "renamed.laz"); }, dir / "renamed.laz", "not supported");
  test::WriteBytes(dir / "text.las", "x y z\n1 2 3\n");
  ExpectErrorNaming([&] { ReadLas(dir / "text.las"); }, dir / "text.las", "LASF");
  std::string format = good;
  format[104] = 11;
  test::WriteBytes(dir / "f11.las", format);
  ExpectErrorNaming([&] { ReadLas(dir / "f11.las"); }, dir / "f11.las", "format 11");
  std::string record = good;
  record[105] = 10;  // 10-byte records cannot hold format 1
  test::WriteBytes(dir / "rec.las", record);
  ExpectErrorNaming([&] { ReadLas(dir / "rec.las"); }, dir / "rec.las", "record length");
  std::string counts = MakeLas(4, 6, xyz, Eigen::Vector3d::Constant(0.01), Eigen::Vector3d::Zero());
  const std::uint32_t legacy = 9;
  std::memcpy(&counts[107], &legacy, 4);
  test::WriteBytes(dir / "counts.las", counts);
  ExpectErrorNaming([&] { ReadLas(dir / "counts.las"); }, dir / "counts.las", "disagree");
}

}  // namespace
}  // namespace voxfuse::io
