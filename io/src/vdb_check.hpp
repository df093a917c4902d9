// Checks a .vdb file's structure before OpenVDB parses it. OpenVDB trusts every count and length in its
// stream (a corrupt string length in the metadata allocates gigabytes; a corrupt tree crashes), so readers run
// these checks first: the header, the file and grid metadata and the grid descriptors must fit the file, and a
// file sealed by voxfuse (metadata "file_crc32") must match its CRC-32. The trees of an unsealed file (another
// tool's, or a map written before voxfuse 0.3) are left to OpenVDB: such files must come from a trusted source.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace voxfuse::io::detail {

/// Name of the Int64 file-metadata field that holds the CRC-32 of the whole file with that field's 8 value bytes
/// read as zero.
inline constexpr const char* kVdbChecksumField = "file_crc32";

struct VdbCheck {
  std::uint32_t file_version = 0;  ///< OpenVDB file format version
  int grid_count = 0;
  bool sealed = false;  ///< the file carries kVdbChecksumField (and it matched)
};

/// @throw voxfuse::Error naming `file` and what is wrong: not a VDB file, a format older than OpenVDB's version
/// 222 (2013), a count or length beyond the file's end, a grid descriptor outside the file, or a checksum
/// mismatch. `require_seal` also refuses a file without a checksum.
VdbCheck CheckVdbFile(const std::filesystem::path& file, bool require_seal = false);

/// Seals a file just written with kVdbChecksumField = 0 in its file metadata: computes the CRC-32 and writes it
/// into that field in place. @throw voxfuse::Error when the field is missing or the file cannot be rewritten.
void SealVdbFile(const std::filesystem::path& file);

/// CRC-32 (IEEE 802.3, as zlib and PNG) of `size` bytes, continuing from `crc` (0 to start).
std::uint32_t Crc32(const void* data, std::size_t size, std::uint32_t crc = 0);

}  // namespace voxfuse::io::detail
