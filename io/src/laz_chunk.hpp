// Internal: decoding one LAZ chunk into uncompressed LAS point records, and reading the chunk table.
#pragma once

#include "laz_arith.hpp"
#include "laz_vlr.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace voxfuse::io::detail {

/// A chunk's content contradicts itself (e.g. its point count or layer sizes); `what` says how.
struct LazCorrupt {
  std::string what;
};

/// Decodes the `count` points of one chunk held in `bytes` into `out` (count * record length bytes, LAS record
/// layout). Pointwise: POINT10/GPSTIME11/RGB12/BYTE v2. @throw LazOverrun, LazCorrupt.
void DecodePointwiseChunk(const LazVlr& vlr, LazBytes bytes, size_t count, unsigned char* out);
/// Layered: POINT14/RGB14/RGBNIR14/BYTE14 v3. @throw LazOverrun, LazCorrupt.
void DecodeLayeredChunk(const LazVlr& vlr, LazBytes bytes, size_t count, unsigned char* out);

struct LazChunkEntry {
  std::uint64_t offset = 0;       ///< file offset of the chunk's first byte
  std::uint64_t bytes = 0;        ///< compressed size
  std::uint64_t point_count = 0;  ///< points in the chunk
  std::uint64_t first_point = 0;  ///< index of its first point in the file
};

/// Decodes the chunk table (u32 version 0, u32 chunk count, then integer-coded sizes and, for variable chunks,
/// point counts) in `table` and lays the chunks out from `first_chunk_offset`. With fixed chunks the point counts
/// are chunk_size except for the last one, which takes the rest of `point_count`.
/// @throw LazOverrun, LazCorrupt (bad version, counts that do not add up to `point_count`).
std::vector<LazChunkEntry> DecodeChunkTable(const LazVlr& vlr, LazBytes table, std::uint64_t first_chunk_offset,
                                            std::uint64_t point_count);

}  // namespace voxfuse::io::detail
