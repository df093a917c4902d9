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

// Random observed voxels with packed values that exercise every bit (no smooth field that compression could hide).
Volume MakeVolume(bool with_color) {
  VolumeConfig config;
  config.voxel_size_m = 0.015;
  config.truncation_m = 0.045;
  config.units = "m";
  Volume volume(config);
  if (with_color) volume.EnableColor();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> coord(-60, 60);  // ~1000 leaves: quick, still many nodes
  std::uniform_int_distribution<int> sdf(-32767, 32767), w(1, 65535);
  std::uniform_real_distribution<float> c(0.0f, 1.0f);
  auto acc = volume.grid().getAccessor();
  for (int n = 0; n < 20000; ++n) {
    const openvdb::Coord ijk(coord(rng), coord(rng), coord(rng) / 2);
    acc.setValueOn(ijk,
                   static_cast<std::int32_t>((static_cast<std::uint32_t>(static_cast<std::uint16_t>(sdf(rng))) << 16) |
                                             static_cast<std::uint32_t>(w(rng))));
    if (with_color) volume.color()->tree().setValue(ijk, openvdb::Vec3f(c(rng), c(rng), c(rng)));
  }
  return volume;
}

void ExpectIdentical(const Volume& a, const Volume& b) {
  EXPECT_EQ(a.voxel_size_m(), b.voxel_size_m());
  EXPECT_EQ(a.truncation_m(), b.truncation_m());
  EXPECT_EQ(a.config().units, b.config().units);
  ASSERT_EQ(a.ActiveVoxelCount(), b.ActiveVoxelCount());
  EXPECT_TRUE(a.grid().tree().hasSameTopology(b.grid().tree()));
  auto acc_b = b.grid().getConstAccessor();
  size_t mismatches = 0;
  for (auto it = a.grid().cbeginValueOn(); it; ++it) {
    std::int32_t v = 0;
    if (!acc_b.probeValue(it.getCoord(), v) || v != *it) ++mismatches;
  }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(a.grid().background(), b.grid().background());
  EXPECT_DOUBLE_EQ(b.grid().voxelSize()[0], a.voxel_size_m());
}

TEST(VdbIo, RoundTripIsBitExact) {
  const auto file = test::ScratchDir("vdb_roundtrip") / "map.vdb";
  const Volume original = MakeVolume(false);
  SaveVolume(original, file);
  const Volume loaded = LoadVolume(file);
  ExpectIdentical(original, loaded);
  EXPECT_EQ(loaded.color(), nullptr);
}

// Maps written by voxfuse 0.1 hold float "tsdf" and "weight" grids: they load, packed to the codec's precision.
TEST(VdbIo, LegacyTwoGridMapLoadsPacked) {
  const auto file = test::ScratchDir("vdb_legacy") / "map.vdb";
  const double voxel = 0.02, trunc = 0.06;
  auto tsdf = openvdb::FloatGrid::create(static_cast<float>(trunc));
  auto weight = openvdb::FloatGrid::create(0.0f);
  tsdf->setName("tsdf"), weight->setName("weight");
  tsdf->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
  weight->setTransform(tsdf->transform().copy());
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> sdf(-0.06f, 0.06f), w(0.5f, 300.0f);
  std::vector<std::pair<openvdb::Coord, std::pair<float, float>>> truth;
  for (int n = 0; n < 2000; ++n) {
    const openvdb::Coord ijk(n % 37, (n / 37) % 29, n / (37 * 29));
    truth.push_back({ijk, {sdf(rng), w(rng)}});
    tsdf->tree().setValueOn(ijk, truth.back().second.first);
    weight->tree().setValueOn(ijk, truth.back().second.second);
  }
  openvdb::MetaMap meta;
  meta.insertMeta("voxel_size_m", openvdb::DoubleMetadata(voxel));
  meta.insertMeta("truncation_m", openvdb::DoubleMetadata(trunc));
  meta.insertMeta("units", openvdb::StringMetadata("m"));
  {
    openvdb::io::File out(file.string());
    out.write(openvdb::GridCPtrVec{tsdf, weight}, meta);
    out.close();
  }
  const Volume loaded = LoadVolume(file);
  EXPECT_EQ(loaded.ActiveVoxelCount(), truth.size());
  for (const auto& [ijk, v] : truth) {
    const auto got = loaded.GetVoxel(ijk);
    ASSERT_TRUE(got);
    EXPECT_NEAR(got->sdf_m, v.first, 0.5 * loaded.codec().sdf_step_m() + 1e-7);  // rounding to the nearest step
    EXPECT_NEAR(got->weight, v.second, 0.5 * VoxelCodec::kWeightStep + 1e-4);
  }
  // Saved again, it is a packed map.
  SaveVolume(loaded, file);
  ExpectIdentical(loaded, LoadVolume(file));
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
  EXPECT_EQ(info.active_voxel_count, original.ActiveVoxelCount());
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
