// The LAZ chunk table: where each chunk starts and how many points it holds, so chunks decode independently.
#include "laz_chunk.hpp"

#include <cstring>

namespace voxfuse::io::detail {

std::vector<LazChunkEntry> DecodeChunkTable(const LazVlr& vlr, LazBytes table, std::uint64_t first_chunk_offset,
                                            std::uint64_t point_count) {
  unsigned char head[8];
  for (unsigned char& c : head) c = table.Next();
  std::uint32_t version, chunk_count;
  std::memcpy(&version, head, 4);
  std::memcpy(&chunk_count, head + 4, 4);
  if (version != 0) throw LazCorrupt{"chunk table version " + std::to_string(version) + " (expected 0)"};
  // Each chunk holds at least one point, so a count above the points is corrupt (and would exhaust memory).
  if (chunk_count > point_count)
    throw LazCorrupt{"chunk table lists " + std::to_string(chunk_count) + " chunks for " + std::to_string(point_count) +
                     " points"};
  std::vector<LazChunkEntry> chunks(chunk_count);
  if (chunk_count == 0) return chunks;

  // Sizes (and for variable chunks point counts) are coded as differences to the previous chunk's.
  const bool variable = vlr.chunk_size == LazVlr::kVariableChunks;
  LazDecoder dec;
  dec.Init(table);
  LazIntegerDecoder ic(32, 2);
  std::int32_t last_count = 0, last_bytes = 0;
  for (auto& chunk : chunks) {
    if (variable) {
      last_count = ic.Decode(dec, last_count, 0);
      chunk.point_count = static_cast<std::uint32_t>(last_count);
    }
    last_bytes = ic.Decode(dec, last_bytes, 1);
    chunk.bytes = static_cast<std::uint32_t>(last_bytes);
  }
  std::uint64_t offset = first_chunk_offset, first = 0;
  for (size_t i = 0; i < chunks.size(); ++i) {
    LazChunkEntry& chunk = chunks[i];
    if (!variable) chunk.point_count = i + 1 < chunks.size() ? vlr.chunk_size : point_count - first;
    if (chunk.point_count == 0 || first + chunk.point_count > point_count ||
        (!variable && chunk.point_count > vlr.chunk_size))
      throw LazCorrupt{"chunk table point counts do not fit the header's " + std::to_string(point_count) + " points"};
    // Even a chunk of identical points costs about 0.008 bits per point (the adaptive models' most likely
    // symbols never reach probability 1), so more than 4096 points per byte is corrupt, not compressible.
    if (chunk.point_count > 4096 * (chunk.bytes + 16))
      throw LazCorrupt{"chunk " + std::to_string(i) + " claims " + std::to_string(chunk.point_count) + " points in " +
                       std::to_string(chunk.bytes) + " bytes"};
    chunk.offset = offset;
    chunk.first_point = first;
    offset += chunk.bytes;
    first += chunk.point_count;
  }
  if (first != point_count)
    throw LazCorrupt{"chunk table holds " + std::to_string(first) + " points, the header " +
                     std::to_string(point_count)};
  return chunks;
}

}  // namespace voxfuse::io::detail
