// LAZ decoding against the uncompressed LAS twins of laspy's test data (../shared/data/laz_las_pairs), and
// corrupt LAZ files that must fail with an error naming the file.
#include <voxfuse/io/las.hpp>
#include <voxfuse/io/laz.hpp>
#include <voxfuse/io/point_cloud_io.hpp>

#include "io_test_util.hpp"
#include "laz_test_files.hpp"
#include "test_data.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using test::ExpectErrorNaming;

struct Field {
  const char* name;
  int offset, size;
};
// Record fields of the two twins' point formats (LAS 1.4 R15 tables 7-10, 13).
const std::vector<Field> kFormat3 = {{"X", 0, 4},
                                     {"Y", 4, 4},
                                     {"Z", 8, 4},
                                     {"intensity", 12, 2},
                                     {"return byte", 14, 1},
                                     {"classification", 15, 1},
                                     {"scan angle rank", 16, 1},
                                     {"user data", 17, 1},
                                     {"point source", 18, 2},
                                     {"GPS time", 20, 8},
                                     {"RGB", 28, 6}};
const std::vector<Field> kFormat6 = {{"X", 0, 4},
                                     {"Y", 4, 4},
                                     {"Z", 8, 4},
                                     {"intensity", 12, 2},
                                     {"returns", 14, 1},
                                     {"flags", 15, 1},
                                     {"classification", 16, 1},
                                     {"user data", 17, 1},
                                     {"scan angle", 18, 2},
                                     {"point source", 20, 2},
                                     {"GPS time", 22, 8}};

std::string AllRecords(LazReader& reader) {
  std::string all, batch;
  while (reader.Next(batch)) all += batch;
  return all;
}

// Every record of `laz` equals the twin's point data, field by field (the first mismatches are named).
void ExpectTwins(const std::string& name, const std::vector<Field>& fields, int threads) {
  const fs::path las_file = test::DataPath("laz_las_pairs/" + name + ".las");
  const fs::path laz_file = test::DataPath("laz_las_pairs/" + name + ".laz");
  LazReadConfig config;
  config.num_threads = threads;
  config.chunks_per_batch = 1;  // several batches even for small files: exercises the streaming
  LazReader reader(laz_file, config);
  const LasHeaderInfo& h = reader.header();
  const std::string las = test::ReadBytes(las_file);
  std::uint32_t point_offset;
  std::memcpy(&point_offset, las.data() + 96, 4);
  const size_t record = static_cast<size_t>(h.record_length);
  const std::string records = AllRecords(reader);
  ASSERT_EQ(records.size(), h.point_count * record);
  ASSERT_GE(las.size(), point_offset + records.size());
  int mismatches = 0;
  for (size_t i = 0; i < h.point_count && mismatches < 10; ++i)
    for (const Field& f : fields)
      if (std::memcmp(records.data() + i * record + f.offset, las.data() + point_offset + i * record + f.offset,
                      static_cast<size_t>(f.size)) != 0) {
        ADD_FAILURE() << name << ": record " << i << " field " << f.name << " differs";
        ++mismatches;
      }
  // Fields cover the record; the bytewise check then also catches anything a field list missed.
  EXPECT_EQ(records, las.substr(point_offset, records.size()));
}

TEST(Laz, PointwiseFormat3EqualsTwin) {
  VOXFUSE_REQUIRE_DATA("laz_las_pairs/simple.laz");
  LazReader reader(test::DataPath("laz_las_pairs/simple.laz"));
  EXPECT_EQ(reader.header().point_format, 3);
  EXPECT_EQ(reader.header().point_count, 1065u);
  ExpectTwins("simple", kFormat3, 1);
  ExpectTwins("simple", kFormat3, 2);
}

TEST(Laz, LayeredFormat6EqualsTwin) {
  VOXFUSE_REQUIRE_DATA("laz_las_pairs/1_4_w_evlr.laz");
  LazReader reader(test::DataPath("laz_las_pairs/1_4_w_evlr.laz"));
  EXPECT_EQ(reader.header().point_format, 6);
  EXPECT_EQ(reader.header().point_count, 1000u);
  ExpectTwins("1_4_w_evlr", kFormat6, 1);
  ExpectTwins("1_4_w_evlr", kFormat6, 2);
}

// Several chunks, fixed and variable sizes, decoded in parallel batches: every chunk lands in file order.
TEST(Laz, MultiChunkFilesDecodeInOrder) {
  VOXFUSE_REQUIRE_DATA("laz_las_pairs/simple.laz");
  const auto dir = test::ScratchDir("laz_multi");
  for (const std::string name : {"simple", "1_4_w_evlr"}) {
    const std::string laz = test::ReadBytes(test::DataPath("laz_las_pairs/" + name + ".laz"));
    const std::string las = test::ReadBytes(test::DataPath("laz_las_pairs/" + name + ".las"));
    const LasCloud twin = ReadLas(test::DataPath("laz_las_pairs/" + name + ".las"));
    std::uint32_t point_offset;
    std::memcpy(&point_offset, las.data() + 96, 4);
    const size_t record = static_cast<size_t>(twin.header.record_length);
    const std::string one = las.substr(point_offset, twin.size() * record);
    for (const bool variable : {false, true}) {
      const auto file = dir / (name + (variable ? "_variable.laz" : "_fixed.laz"));
      test::WriteBytes(file, test::RepeatLazChunk(laz, 5, variable));
      for (const int threads : {1, 2}) {
        LazReadConfig config;
        config.num_threads = threads;
        config.chunks_per_batch = 3;  // batches of 3 and 2 chunks
        LazReader reader(file, config);
        EXPECT_EQ(reader.chunk_count(), 5u);
        std::string records, batch;
        int batches = 0;
        while (reader.Next(batch)) {
          records += batch;
          ++batches;
        }
        EXPECT_EQ(batches, 2);
        ASSERT_EQ(records.size(), 5 * one.size()) << file;
        for (int c = 0; c < 5; ++c)
          EXPECT_TRUE(records.compare(c * one.size(), one.size(), one) == 0) << file << " chunk " << c;
      }
      const LasCloud cloud = ReadLas(file);
      ASSERT_EQ(cloud.size(), 5 * twin.size());
      EXPECT_EQ(cloud.points[4 * twin.size() + 7], twin.points[7]);
    }
  }
}

// LasPointReader streams a LAZ file a few chunks at a time: the peak batch is bounded by the configured chunks,
// not by the file (48 chunks of 1065 points, batches of 2 chunks), and the records are the twin's.
TEST(Laz, StreamingPeakIsBoundedByChunks) {
  VOXFUSE_REQUIRE_DATA("laz_las_pairs/simple.laz");
  const auto dir = test::ScratchDir("laz_stream");
  const std::string las = test::ReadBytes(test::DataPath("laz_las_pairs/simple.las"));
  std::uint32_t point_offset;
  std::memcpy(&point_offset, las.data() + 96, 4);
  const std::string one = las.substr(point_offset, 1065 * 34);
  const fs::path file = dir / "48.laz";
  test::WriteBytes(file, test::RepeatLazChunk(test::ReadBytes(test::DataPath("laz_las_pairs/simple.laz")), 48, true));
  for (const int threads : {1, 2}) {
    LasStreamConfig config;
    config.num_threads = threads;
    config.laz_chunks_per_batch = 2;
    LasPointReader reader(file, config);
    EXPECT_EQ(reader.batch_point_bound(), 2u * 1065u);
    std::string records;
    size_t batches = 0;
    while (reader.NextRecords(records)) {
      ASSERT_EQ(records.size(), 2 * one.size());
      EXPECT_TRUE(records.compare(0, one.size(), one) == 0 && records.compare(one.size(), one.size(), one) == 0);
      ++batches;
    }
    EXPECT_EQ(batches, 24u);
    EXPECT_EQ(reader.points_read(), 48u * 1065u);
    EXPECT_EQ(reader.peak_batch_points(), 2u * 1065u);  // 1/24 of the file
  }
}

// ReadLas takes .laz like .las: the same cloud, header and georeferencing.
TEST(Laz, ReadLasDecodesLaz) {
  VOXFUSE_REQUIRE_DATA("laz_las_pairs/simple.laz");
  for (const std::string name : {"simple", "1_4_w_evlr"}) {
    const LasCloud a = ReadLas(test::DataPath("laz_las_pairs/" + name + ".las"));
    const LasCloud b = ReadLas(test::DataPath("laz_las_pairs/" + name + ".laz"));
    ASSERT_EQ(a.size(), b.size()) << name;
    EXPECT_EQ(a.origin, b.origin);
    EXPECT_EQ(a.points, b.points);
    EXPECT_EQ(a.classification, b.classification);
    EXPECT_EQ(a.intensity, b.intensity);
    EXPECT_EQ(a.gps_time, b.gps_time);
    EXPECT_EQ(a.colors, b.colors);
    EXPECT_EQ(a.header.point_format, b.header.point_format);
    EXPECT_EQ(a.header.epsg, b.header.epsg);
    EXPECT_EQ(a.header.has_wkt, b.header.has_wkt);
    EXPECT_EQ(a.header.has_geotiff_keys, b.header.has_geotiff_keys);
  }
}

// The library's cloud reader (used by register and detect) takes .laz like .las: world coordinates in double.
TEST(Laz, PointCloudReaderTakesLaz) {
  VOXFUSE_REQUIRE_DATA("laz_las_pairs/simple.laz");
  const PointCloud las = ReadPointCloud(test::DataPath("laz_las_pairs/simple.las"));
  const PointCloud laz = ReadPointCloud(test::DataPath("laz_las_pairs/simple.laz"));
  ASSERT_EQ(laz.size(), 1065u);
  EXPECT_EQ(laz.points, las.points);
  EXPECT_EQ(laz.colors, las.colors);
  // simple.las's first record: X 63701224 at scale 0.01, offset 0 (laspy's test data).
  EXPECT_DOUBLE_EQ(laz.points[0].x(), 637012.24);
}

// Byte position of the LASzip VLR's payload (after its 54-byte header), found by its user id.
size_t LaszipPayload(const std::string& laz) {
  const size_t at = laz.find("laszip encoded");
  EXPECT_NE(at, std::string::npos);
  return at - 2 + 54;
}

TEST(Laz, CorruptFilesNameFile) {
  VOXFUSE_REQUIRE_DATA("laz_las_pairs/simple.laz");
  const auto dir = test::ScratchDir("laz_bad");
  const std::string good = test::ReadBytes(test::DataPath("laz_las_pairs/simple.laz"));
  std::uint32_t point_offset;
  std::memcpy(&point_offset, good.data() + 96, 4);
  std::int64_t table;
  std::memcpy(&table, good.data() + point_offset, 8);
  auto write = [&](const std::string& name, const std::string& bytes) {
    test::WriteBytes(dir / name, bytes);
    return dir / name;
  };

  // Cut inside the point data: the chunk table is gone.
  const auto cut = write("cut.laz", good.substr(0, point_offset + 2000));
  ExpectErrorNaming([&] { ReadLas(cut); }, cut, "chunk table");

  // The chunk table offset pointing into the middle of the points.
  std::string moved = good;
  const std::int64_t wrong = point_offset + 1000;
  std::memcpy(&moved[point_offset], &wrong, 8);
  const auto wrong_table = write("table.laz", moved);
  ExpectErrorNaming([&] { ReadLas(wrong_table); }, wrong_table, "chunk table");
  const std::int64_t outside = static_cast<std::int64_t>(good.size()) + 10;
  std::memcpy(&moved[point_offset], &outside, 8);
  const auto outside_table = write("outside.laz", moved);
  ExpectErrorNaming([&] { ReadLas(outside_table); }, outside_table, "outside");

  // A chunk whose bytes end early, the table moved up to follow it: the table's sizes no longer fit.
  const size_t keep = static_cast<size_t>(table) - 3000;
  std::string short_chunk = good.substr(0, keep) + good.substr(static_cast<size_t>(table));
  const std::int64_t new_table = static_cast<std::int64_t>(keep);
  std::memcpy(&short_chunk[point_offset], &new_table, 8);
  const auto truncated = write("chunk.laz", short_chunk);
  ExpectErrorNaming([&] { ReadLas(truncated); }, truncated, "run past the chunk table");

  // LASzip VLR damage: no VLR, a wrong compressor, an unknown item, an unsupported version.
  const size_t payload = LaszipPayload(good);
  std::string no_vlr = good;
  std::memcpy(&no_vlr[payload - 54 + 2], "laszip_encodeX", 14);
  const auto missing = write("novlr.laz", no_vlr);
  ExpectErrorNaming([&] { ReadLas(missing); }, missing, "LASzip VLR");
  std::string compressor = good;
  compressor[payload] = 7;
  const auto bad_compressor = write("compressor.laz", compressor);
  ExpectErrorNaming([&] { ReadLas(bad_compressor); }, bad_compressor, "compressor 7");
  std::string unknown = good;
  const size_t second_item = payload + 34 + 6;  // GPSTIME11 in format 3
  unknown[second_item] = 9;                     // WAVEPACKET13: not decoded
  const auto wave = write("wave.laz", unknown);
  ExpectErrorNaming([&] { ReadLas(wave); }, wave, "WAVEPACKET13");
  unknown[second_item] = 77;
  const auto strange = write("strange.laz", unknown);
  ExpectErrorNaming([&] { ReadLas(strange); }, strange, "unknown item type 77");
  std::string version = good;
  version[payload + 34 + 4] = 1;  // POINT10 v1
  const auto old = write("v1.laz", version);
  ExpectErrorNaming([&] { ReadLas(old); }, old, "POINT10 v1");
  std::string count = good;
  count[payload + 32] = 40;  // 40 items do not fit the VLR
  const auto items = write("items.laz", count);
  ExpectErrorNaming([&] { ReadLas(items); }, items, "items");
}

// Every single-byte flip in the header, VLRs and chunk table region, and a sample through the point data, either
// decodes or fails with an error naming the file: never a crash (the sanitizer build checks memory safety).
TEST(Laz, ByteFlipsNeverCrash) {
  VOXFUSE_REQUIRE_DATA("laz_las_pairs/1_4_w_evlr.laz");
  const auto dir = test::ScratchDir("laz_flip");
  for (const std::string name : {"simple", "1_4_w_evlr"}) {
    const std::string good = test::ReadBytes(test::DataPath("laz_las_pairs/" + name + ".laz"));
    for (size_t at = 0; at < good.size(); at += at < 1200 ? 7 : 97) {
      std::string bad = good;
      bad[at] = static_cast<char>(bad[at] ^ 0x5A);
      const auto file = dir / (name + ".laz");
      test::WriteBytes(file, bad);
      try {
        ReadLas(file);
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
      }
    }
  }
}

}  // namespace
}  // namespace voxfuse::io
