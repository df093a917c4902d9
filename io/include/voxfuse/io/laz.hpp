// LAZ (LASzip-compressed LAS) point records, streamed chunk by chunk in bounded memory.
#pragma once

#include <voxfuse/io/las.hpp>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

namespace voxfuse::io {

struct LazReadConfig {
  int num_threads = 0;          ///< chunks decoded in parallel; 0 = OpenMP default (voxfuse::ThreadCount)
  size_t chunks_per_batch = 0;  ///< chunks per Next() call; 0 = 2 per thread. Memory is about this many chunks.
};

/// Decodes a LAZ file (LAZ specification 1.4): the pointwise-chunked compressor of point formats 0-5 (items
/// POINT10, GPSTIME11, RGB12, BYTE, version 2) and the layered-chunked compressor of formats 6-10 (POINT14, RGB14,
/// RGBNIR14, BYTE14, version 3). Chunks are independent, so each Next() decodes a batch of them in parallel and
/// returns their points as uncompressed LAS records: the result is byte-identical to the LAS file's point data.
/// Not thread-safe; one reader per thread.
class LazReader {
 public:
  /// Reads the header, VLRs and chunk table.
  /// @throw voxfuse::Error naming the file: missing, not LAS, not compressed, no or a malformed LASzip VLR, an
  /// item or version not supported (named, e.g. "WAVEPACKET13 v2"), or a chunk table that is missing, corrupt or
  /// outside the file.
  explicit LazReader(const std::filesystem::path& file, const LazReadConfig& config = {});
  ~LazReader();
  LazReader(LazReader&&) noexcept;
  LazReader& operator=(LazReader&&) noexcept;

  /// Header fields as ReadLas reports them; point_format without the compression bit.
  const LasHeaderInfo& header() const;
  std::uint64_t chunk_count() const;
  /// Points of the largest chunk: a batch holds at most chunks_per_batch times this many.
  std::uint64_t largest_chunk_points() const;
  /// Chunks per Next() as configured (chunks_per_batch, or 2 per thread).
  size_t chunks_per_batch() const;

  /// Replaces `records` with the next batch of points in file order (header().record_length bytes each, LAS
  /// layout); false, with `records` empty, once every point was returned.
  /// @throw voxfuse::Error naming the file and the chunk when a chunk is truncated or corrupt.
  bool Next(std::string& records);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace voxfuse::io
