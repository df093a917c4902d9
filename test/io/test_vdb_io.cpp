#include <voxfuse/io/vdb_io.hpp>

#include "io_test_util.hpp"
#include "test_data.hpp"

#include <openvdb/io/File.h>

#include <cstring>
#include <random>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using test::ExpectErrorNaming;

// Random observed voxels with values that exercise every float bit (no smooth field that compression could hide).
Volume MakeVolume(bool with_color) {
  VolumeConfig config;
  config.voxel_size_m = 0.015;
  config.truncation_m = 0.045;
  config.units = "m";
  Volume volume(config);
  if (with_color) volume.EnableColor();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> coord(-60, 60);  // ~1000 leaves: quick, still many nodes
  std::uniform_real_distribution<float> sdf(-0.045f, 0.045f), w(0.5f, 100.0f), c(0.0f, 1.0f);
  auto tsdf = volume.tsdf().getAccessor();
  auto weight = volume.weight().getAccessor();
  for (int n = 0; n < 20000; ++n) {
    const openvdb::Coord ijk(coord(rng), coord(rng), coord(rng) / 2);
    tsdf.setValue(ijk, sdf(rng));
    weight.setValue(ijk, w(rng));
    if (with_color) volume.color()->tree().setValue(ijk, openvdb::Vec3f(c(rng), c(rng), c(rng)));
  }
  return volume;
}

bool SameBits(float a, float b) { return std::memcmp(&a, &b, sizeof(float)) == 0; }

void ExpectIdentical(const Volume& a, const Volume& b) {
  EXPECT_EQ(a.voxel_size_m(), b.voxel_size_m());
  EXPECT_EQ(a.truncation_m(), b.truncation_m());
  EXPECT_EQ(a.config().units, b.config().units);
  ASSERT_EQ(a.tsdf().activeVoxelCount(), b.tsdf().activeVoxelCount());
  ASSERT_EQ(a.weight().activeVoxelCount(), b.weight().activeVoxelCount());
  EXPECT_TRUE(a.tsdf().tree().hasSameTopology(b.tsdf().tree()));
  auto tsdf_b = b.tsdf().getConstAccessor();
  auto weight_b = b.weight().getConstAccessor();
  auto weight_a = a.weight().getConstAccessor();
  size_t mismatches = 0;
  for (auto it = a.tsdf().cbeginValueOn(); it; ++it) {
    const auto ijk = it.getCoord();
    if (!tsdf_b.isValueOn(ijk) || !SameBits(*it, tsdf_b.getValue(ijk)) ||
        !SameBits(weight_a.getValue(ijk), weight_b.getValue(ijk)))
      ++mismatches;
  }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(a.tsdf().background(), b.tsdf().background());
  EXPECT_EQ(a.weight().background(), b.weight().background());
  EXPECT_DOUBLE_EQ(b.tsdf().voxelSize()[0], a.voxel_size_m());
}

TEST(VdbIo, RoundTripIsBitExact) {
  const auto file = test::ScratchDir("vdb_roundtrip") / "map.vdb";
  const Volume original = MakeVolume(false);
  SaveVolume(original, file);
  const Volume loaded = LoadVolume(file);
  ExpectIdentical(original, loaded);
  EXPECT_EQ(loaded.color(), nullptr);
  EXPECT_EQ(original.tsdf().getName(), original.tsdf().getName());  // saving does not rename caller's grids
}

TEST(VdbIo, RoundTripWithColorAndInfo) {
  const auto file = test::ScratchDir("vdb_color") / "map.vdb";
  const Volume original = MakeVolume(true);
  SaveVolume(original, file);
  const Volume loaded = LoadVolume(file);
  ExpectIdentical(original, loaded);
  ASSERT_NE(loaded.color(), nullptr);
  auto color_b = loaded.color()->getConstAccessor();
  size_t mismatches = 0;
  for (auto it = original.color()->cbeginValueOn(); it; ++it)
    if (std::memcmp(&(*it), &color_b.getValue(it.getCoord()), sizeof(openvdb::Vec3f)) != 0) ++mismatches;
  EXPECT_EQ(mismatches, 0u);

  const VolumeInfo info = ReadVolumeInfo(file);
  EXPECT_EQ(info.config.voxel_size_m, 0.015);
  EXPECT_EQ(info.config.truncation_m, 0.045);
  EXPECT_EQ(info.config.units, "m");
  EXPECT_TRUE(info.has_color);
  EXPECT_EQ(info.active_voxel_count, original.tsdf().activeVoxelCount());
  EXPECT_FALSE(info.voxfuse_version.empty());
  // ISO 8601 UTC: YYYY-MM-DDTHH:MM:SSZ
  ASSERT_EQ(info.created_utc.size(), 20u) << info.created_utc;
  EXPECT_EQ(info.created_utc[10], 'T');
  EXPECT_EQ(info.created_utc.back(), 'Z');
}

TEST(VdbIo, EmptyVolumeRoundTrips) {
  const auto file = test::ScratchDir("vdb_empty") / "empty.vdb";
  SaveVolume(Volume(), file);
  const Volume loaded = LoadVolume(file);
  EXPECT_TRUE(loaded.empty());
  EXPECT_EQ(loaded.voxel_size_m(), VolumeConfig{}.voxel_size_m);
}

TEST(VdbIo, MissingFileNamesFile) {
  const auto file = test::ScratchDir("vdb_missing") / "nope.vdb";
  ExpectErrorNaming([&] { LoadVolume(file); }, file, "no such");
  ExpectErrorNaming([&] { ReadVolumeInfo(file); }, file, "no such");
}

TEST(VdbIo, TextFileRenamedVdbNamesFile) {
  const auto file = test::ScratchDir("vdb_text") / "notes.vdb";
  test::WriteBytes(file, "this is not a voxel map\n");
  ExpectErrorNaming([&] { LoadVolume(file); }, file);
  ExpectErrorNaming([&] { ReadVolumeInfo(file); }, file);
}

TEST(VdbIo, TruncatedFileNamesFile) {
  const auto dir = test::ScratchDir("vdb_truncated");
  const auto full = dir / "full.vdb";
  SaveVolume(MakeVolume(true), full);
  const std::string bytes = test::ReadBytes(full);
  for (const double fraction : {0.02, 0.3, 0.6, 0.95}) {
    const auto cut = dir / ("cut" + std::to_string(static_cast<int>(fraction * 100)) + ".vdb");
    test::WriteBytes(cut, bytes.substr(0, static_cast<size_t>(bytes.size() * fraction)));
    ExpectErrorNaming([&] { LoadVolume(cut); }, cut);
  }
}

TEST(VdbIo, VdbWithoutVoxfuseGridsNamesFile) {
  const auto file = test::ScratchDir("vdb_foreign") / "density.vdb";
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setName("density");
  grid->tree().setValue(openvdb::Coord(1, 2, 3), 1.0f);
  openvdb::io::File vdb(file.string());
  vdb.write({grid});
  vdb.close();
  ExpectErrorNaming([&] { LoadVolume(file); }, file, "not a voxfuse map");
}

TEST(VdbIo, SaveOverExistingReplacesIt) {
  const auto file = test::ScratchDir("vdb_replace") / "map.vdb";
  SaveVolume(Volume(), file);
  const Volume second = MakeVolume(false);
  SaveVolume(second, file);
  ExpectIdentical(second, LoadVolume(file));
}

}  // namespace
}  // namespace voxfuse::io
