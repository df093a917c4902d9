// Internal: the LASzip VLR (user id "laszip encoded", record 22204) that says how a LAZ file's points are coded.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace voxfuse::io::detail {

enum class LazItemType : std::uint16_t {
  kByte = 0,
  kPoint10 = 6,
  kGpsTime11 = 7,
  kRgb12 = 8,
  kWavePacket13 = 9,
  kPoint14 = 10,
  kRgb14 = 11,
  kRgbNir14 = 12,
  kWavePacket14 = 13,
  kByte14 = 14,
};

struct LazItem {
  std::uint16_t type = 0, size = 0, version = 0;
};

struct LazVlr {
  static constexpr std::uint32_t kVariableChunks = 0xFFFFFFFFu;
  std::uint16_t compressor = 0;  ///< 2 pointwise-chunked, 3 layered-chunked (1 = unchunked pointwise, refused)
  std::uint32_t chunk_size = 0;  ///< points per chunk, or kVariableChunks (sizes in the chunk table)
  std::vector<LazItem> items;    ///< in record order; their sizes add up to the record length
  bool layered() const { return compressor == 3; }
};

/// Human-readable item name ("POINT10 v2") for error messages.
std::string LazItemName(const LazItem& item);

/// Finds and parses the LASzip VLR among the `vlr_count` VLRs in [header_size, point_offset) of `head`, and
/// checks that this decoder supports every item: pointwise POINT10/GPSTIME11/RGB12/BYTE v2 for formats 0-5,
/// layered POINT14/RGB14/RGBNIR14/BYTE14 v3 for formats 6-10, item sizes matching the record length.
/// @throw voxfuse::Error naming the file (and the item) when the VLR is missing or malformed, or an item, item
/// version or compressor is not supported (WAVEPACKET13/14 among them).
LazVlr ParseLazVlr(const std::string& head, size_t header_size, size_t vlr_count, size_t point_offset, int point_format,
                   int record_length, const std::filesystem::path& file);

}  // namespace voxfuse::io::detail
