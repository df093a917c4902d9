// The checks that run before OpenVDB parses a .vdb file (io/src/vdb_check.hpp): structure bounded by the file's
// size, and the CRC-32 seal of maps written by voxfuse.
#include <voxfuse/io/vdb_io.hpp>

#include "io_test_util.hpp"
#include "test_data.hpp"
#include "vdb_check.hpp"

#include <openvdb/io/File.h>

#include <random>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using test::ExpectErrorNaming;

Volume SmallVolume() {
  VolumeConfig config;
  config.voxel_size_m = 0.05;
  config.truncation_m = 0.15;
  Volume volume(config);
  for (int i = 0; i < 300; ++i) volume.SetVoxel(openvdb::Coord(i % 17, i / 17, i % 5), 0.001f * i - 0.1f, 1.0f + i % 9);
  return volume;
}

TEST(VdbCheck, Crc32MatchesTheStandardCheckValue) {
  // The check value of CRC-32/ISO-HDLC (zlib, PNG): CRC of the ASCII digits "123456789".
  EXPECT_EQ(detail::Crc32("123456789", 9), 0xCBF43926u);
  // Continuing over a split buffer gives the same CRC as one call (the slice-by-8 and byte tails agree).
  const std::string text = "voxfuse seals every map it writes with a CRC-32 of the whole file";
  EXPECT_EQ(detail::Crc32(text.data() + 13, text.size() - 13, detail::Crc32(text.data(), 13)),
            detail::Crc32(text.data(), text.size()));
}

TEST(VdbCheck, SavedMapsAreSealedAndLoad) {
  const auto file = test::ScratchDir("vdb_check_sealed") / "map.vdb";
  SaveVolume(SmallVolume(), file);
  const auto check = detail::CheckVdbFile(file, /*require_seal=*/true);
  EXPECT_TRUE(check.sealed);
  EXPECT_EQ(check.grid_count, 1);
  EXPECT_EQ(LoadVolume(file, UnsealedMaps::kRefuse).ActiveVoxelCount(), 300u);
}

// Any single flipped byte changes the CRC (CRC-32 detects every burst error shorter than 33 bits), so every
// damaged copy is refused before OpenVDB reads it.
TEST(VdbCheck, EveryFlippedByteIsRefused) {
  const auto dir = test::ScratchDir("vdb_check_flip");
  SaveVolume(SmallVolume(), dir / "map.vdb");
  const std::string good = test::ReadBytes(dir / "map.vdb");
  size_t refused = 0, tried = 0;
  for (size_t at = 0; at < good.size(); at += 1 + good.size() / 400) {
    std::string bad = good;
    bad[at] = static_cast<char>(bad[at] ^ 0x5A);
    test::WriteBytes(dir / "bad.vdb", bad);
    ++tried;
    try {
      LoadVolume(dir / "bad.vdb");
    } catch (const Error&) {
      ++refused;
    }
  }
  EXPECT_EQ(refused, tried);
}

TEST(VdbCheck, RandomBytesAfterAValidHeaderAreRefusedQuickly) {
  // Issue #15: OpenVDB's metadata reader allocated 5 GB for such a file.
  const auto dir = test::ScratchDir("vdb_check_random");
  SaveVolume(SmallVolume(), dir / "map.vdb");
  std::string bytes = test::ReadBytes(dir / "map.vdb");
  std::mt19937 rng(3);
  for (size_t i = 64; i < bytes.size(); ++i) bytes[i] = static_cast<char>(rng());
  test::WriteBytes(dir / "random.vdb", bytes);
  ExpectErrorNaming([&] { LoadVolume(dir / "random.vdb"); }, dir / "random.vdb", "corrupt");
  ExpectErrorNaming([&] { ReadVolumeInfo(dir / "random.vdb"); }, dir / "random.vdb", "corrupt");
}

TEST(VdbCheck, TruncatedCopiesAreRefused) {
  const auto dir = test::ScratchDir("vdb_check_truncated");
  SaveVolume(SmallVolume(), dir / "map.vdb");
  const std::string good = test::ReadBytes(dir / "map.vdb");
  for (size_t keep : {size_t{0}, size_t{7}, size_t{30}, size_t{61}, size_t{200}, good.size() / 2, good.size() - 1}) {
    test::WriteBytes(dir / "cut.vdb", good.substr(0, keep));
    ExpectErrorNaming([&] { LoadVolume(dir / "cut.vdb"); }, dir / "cut.vdb");
  }
}

TEST(VdbCheck, UnsealedMapsLoadUnlessRefused) {
  // A map as voxfuse 0.2 wrote it: the voxfuse metadata, no checksum.
  const auto file = test::ScratchDir("vdb_check_unsealed") / "map.vdb";
  const Volume volume = SmallVolume();
  openvdb::MetaMap meta;
  meta.insertMeta("voxel_size_m", openvdb::DoubleMetadata(volume.voxel_size_m()));
  meta.insertMeta("truncation_m", openvdb::DoubleMetadata(volume.truncation_m()));
  meta.insertMeta("units", openvdb::StringMetadata("m"));
  openvdb::io::File vdb(file.string());
  vdb.write(openvdb::GridCPtrVec{volume.grid_ptr()}, meta);
  vdb.close();
  EXPECT_FALSE(detail::CheckVdbFile(file).sealed);
  EXPECT_EQ(LoadVolume(file).ActiveVoxelCount(), 300u);
  ExpectErrorNaming([&] { LoadVolume(file, UnsealedMaps::kRefuse); }, file, "no voxfuse checksum");
}

TEST(VdbCheck, AbsurdMetadataLengthIsRefusedBeforeAllocating) {
  // A valid header followed by one metadata field whose name claims 4 GB.
  const auto dir = test::ScratchDir("vdb_check_bomb");
  SaveVolume(SmallVolume(), dir / "map.vdb");
  std::string bytes = test::ReadBytes(dir / "map.vdb").substr(0, 57);  // magic .. UUID
  const std::int32_t count = 1;
  const std::uint32_t length = 0xFFFFFFF0u;
  bytes.append(reinterpret_cast<const char*>(&count), 4).append(reinterpret_cast<const char*>(&length), 4);
  bytes.append(100, 'x');
  test::WriteBytes(dir / "bomb.vdb", bytes);
  ExpectErrorNaming([&] { LoadVolume(dir / "bomb.vdb"); }, dir / "bomb.vdb", "metadata name needs 4294967280 bytes");
}

}  // namespace
}  // namespace voxfuse::io
