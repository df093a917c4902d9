#include <voxfuse/core/error.hpp>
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
  // Bit 0x80 without a LASzip VLR is not LAZ: an unknown format byte, named.
  ExpectErrorNaming([&] { ReadLas(dir / "c.las"); }, dir / "c.las", "format byte 129: bit 0x80 marks LAZ");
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

// Issue 15: format 99 (bit 6 set) and other unknown bytes are unknown formats, never "LAZ compressed".
TEST(Las, UnknownFormatBytesAreNamed) {
  const auto dir = test::ScratchDir("las_format_byte");
  const std::string good = MakeLas(2, 1, {{1, 2, 3}}, Eigen::Vector3d::Constant(0.01), Eigen::Vector3d::Zero());
  for (const int byte : {99, 64, 11, 127, 0x80 | 11, 0xFF}) {
    std::string bytes = good;
    bytes[104] = static_cast<char>(byte);
    const fs::path file = dir / ("f" + std::to_string(byte) + ".las");
    test::WriteBytes(file, bytes);
    ExpectErrorNaming([&] { ReadLas(file); }, file, "unknown or unsupported LAS point data format " + std::to_string(byte));
    try {
      ReadLas(file);
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).find("LAZ compressed"), std::string::npos) << e.what();
    }
  }
}

// Policy (LasStreamConfig): a point outside the header bounds by more than one scale step fails the file.
TEST(Las, PointsOutsideHeaderBoundsAreRejected) {
  const auto dir = test::ScratchDir("las_bounds");
  const Eigen::Vector3d scale = Eigen::Vector3d::Constant(0.01);
  const std::vector<Eigen::Vector3i> xyz = {{0, 0, 0}, {100, 200, 300}, {50, 60, 70}};
  std::string bytes = MakeLas(2, 1, xyz, scale, Eigen::Vector3d::Zero());
  test::WriteBytes(dir / "ok.las", bytes);
  EXPECT_EQ(ReadLas(dir / "ok.las").size(), 3u);
  // One scale step of slack (bounds rounded to the resolution): x = 101 is 1.01, max x 1.00 - accepted.
  const std::int32_t edge = 101, beyond = 102;
  const size_t third_x = 227 + 2 * 28;
  std::memcpy(&bytes[third_x], &edge, 4);
  test::WriteBytes(dir / "edge.las", bytes);
  EXPECT_EQ(ReadLas(dir / "edge.las").size(), 3u);
  std::memcpy(&bytes[third_x], &beyond, 4);
  test::WriteBytes(dir / "out.las", bytes);
  ExpectErrorNaming([&] { ReadLas(dir / "out.las"); }, dir / "out.las", "point 2 at (1.02");
  // Random records under a valid header: rejected, by ReadLas and by the record copier alike.
  std::string noise = MakeLas(2, 1, std::vector<Eigen::Vector3i>(50, Eigen::Vector3i(5, 5, 5)), scale,
                              Eigen::Vector3d::Zero());
  std::uint32_t state = 12345;
  for (size_t i = 227; i < noise.size(); ++i) {
    state = state * 1664525u + 1013904223u;
    noise[i] = static_cast<char>(state >> 24);
  }
  test::WriteBytes(dir / "noise.las", noise);
  ExpectErrorNaming([&] { ReadLas(dir / "noise.las"); }, dir / "noise.las", "outside the header bounds");
  ExpectErrorNaming([&] { WriteLasRecordsOf(dir / "noise.las", dir / "copy.las"); }, dir / "noise.las",
                    "outside the header bounds");
}

// A header counting more points than the file can hold fails before any point buffer is allocated: 2^40 records
// of 30 bytes would be 33 TB, so reaching an allocation would throw std::bad_alloc, not this error.
TEST(Las, HugeHeaderCountFailsBeforeAllocating) {
  const auto dir = test::ScratchDir("las_count");
  std::string bytes = MakeLas(4, 6, {{1, 2, 3}, {4, 5, 6}}, Eigen::Vector3d::Constant(0.01), Eigen::Vector3d::Zero());
  const std::uint64_t huge = 1ull << 40;
  std::memcpy(&bytes[247], &huge, 8);
  test::WriteBytes(dir / "huge.las", bytes);
  ExpectErrorNaming([&] { ReadLas(dir / "huge.las"); }, dir / "huge.las", "header counts 1099511627776 points, file holds 2");
  ExpectErrorNaming([&] { LasPointReader reader(dir / "huge.las"); }, dir / "huge.las", "truncated LAS");
}

// LasPointReader streams the records in batches no larger than configured, in file order.
TEST(Las, StreamingReaderBatchesAreBounded) {
  VOXFUSE_REQUIRE_DATA("laz_las_pairs/simple.las");
  const fs::path file = test::DataPath("laz_las_pairs/simple.las");
  const std::string bytes = test::ReadBytes(file);
  LasStreamConfig config;
  config.las_batch_points = 100;
  LasPointReader reader(file, config);
  EXPECT_EQ(reader.batch_point_bound(), 100u);
  std::string records, all;
  size_t batches = 0;
  while (reader.NextRecords(records)) {
    ++batches;
    all += records;
    EXPECT_LE(records.size(), 100u * 34u);
  }
  EXPECT_EQ(batches, 11u);  // 1065 points: 10 full batches and 65
  EXPECT_EQ(reader.points_read(), 1065u);
  EXPECT_EQ(reader.peak_batch_points(), 100u);
  std::uint32_t offset;
  std::memcpy(&offset, bytes.data() + 96, 4);
  EXPECT_TRUE(all == bytes.substr(offset, 1065 * 34));
  // Next(LasCloud&) batches concatenate to ReadLas (colours raw in batches, scaled by ReadLas).
  const LasCloud whole = ReadLas(file);
  LasPointReader again(file, config);
  LasCloud batch;
  size_t i = 0;
  std::vector<Eigen::Vector3f> raw;
  while (again.Next(batch)) {
    EXPECT_EQ(batch.origin, whole.origin);
    for (size_t q = 0; q < batch.size(); ++q, ++i) {
      ASSERT_EQ(batch.points[q], whole.points[i]);
      ASSERT_EQ(batch.classification[q], whole.classification[i]);
      ASSERT_EQ(batch.gps_time[q], whole.gps_time[i]);
      raw.push_back(batch.colors[q]);
    }
  }
  EXPECT_EQ(i, 1065u);
  // ReadLas scales by the whole file's range: 8-bit colours (this file) by 255, 16-bit by 65535.
  float most = 0.0f;
  for (const auto& c : raw) most = std::max(most, c.maxCoeff());
  const float full = most > 255.0f ? 65535.0f : 255.0f;
  for (size_t q = 0; q < raw.size(); ++q) ASSERT_EQ(raw[q] / full, whole.colors[q]);
  EXPECT_TRUE(batch.points.empty());
}

}  // namespace
}  // namespace voxfuse::io
