#include <voxfuse/io/laz.hpp>

#include <voxfuse/core/parallel.hpp>

#include "file_util.hpp"
#include "las_header.hpp"
#include "laz_chunk.hpp"

#include <algorithm>
#include <fstream>

namespace voxfuse::io {

namespace fs = std::filesystem;
using detail::Fail;

struct LazReader::Impl {
  fs::path file;
  LazReadConfig config;
  std::ifstream in;
  LasHeaderInfo header;
  detail::LazVlr vlr;
  std::vector<detail::LazChunkEntry> chunks;
  size_t next_chunk = 0;
  std::string compressed;  ///< reused batch buffer

  std::string ReadAt(std::uint64_t offset, std::uint64_t size, const char* what) {
    std::string bytes(static_cast<size_t>(size), '\0');
    in.clear();
    in.seekg(static_cast<std::streamoff>(offset));
    in.read(bytes.data(), static_cast<std::streamsize>(size));
    if (!in) Fail(file, std::string("cannot read the ") + what + " (truncated LAZ file?)");
    return bytes;
  }

  void ReadChunkTable(const detail::LasLayout& layout, std::uint64_t file_size) {
    // The point data starts with the chunk table's offset; -1 means the writer could not seek back and stored
    // the offset in the file's last 8 bytes instead.
    if (layout.point_offset + 8 > file_size) Fail(file, "truncated LAZ: no chunk table offset after the header");
    std::int64_t table_offset =
        detail::LoadAt<std::int64_t>(ReadAt(layout.point_offset, 8, "chunk table offset").data());
    if (table_offset == -1)
      table_offset = detail::LoadAt<std::int64_t>(ReadAt(file_size - 8, 8, "chunk table offset").data());
    const std::uint64_t first_chunk = layout.point_offset + 8;
    if (table_offset < static_cast<std::int64_t>(first_chunk) ||
        static_cast<std::uint64_t>(table_offset) + 8 > file_size)
      Fail(file, "bad LAZ: chunk table offset " + std::to_string(table_offset) + " outside the point data (" +
                     std::to_string(first_chunk) + ".." + std::to_string(file_size) + ")");
    // The table is a few bytes per chunk; read no more than a generous bound of it (EVLRs may follow).
    const std::string head = ReadAt(static_cast<std::uint64_t>(table_offset), 8, "chunk table");
    const auto chunk_count = detail::LoadAt<std::uint32_t>(head.data() + 4);
    const std::uint64_t bound = 8 + 24ull * chunk_count + 64;
    const std::string table = ReadAt(static_cast<std::uint64_t>(table_offset),
                                     std::min<std::uint64_t>(bound, file_size - table_offset), "chunk table");
    detail::LazBytes bytes{reinterpret_cast<const unsigned char*>(table.data()),
                           reinterpret_cast<const unsigned char*>(table.data() + table.size())};
    try {
      chunks = detail::DecodeChunkTable(vlr, bytes, first_chunk, header.point_count);
    } catch (const detail::LazOverrun&) {
      Fail(file, "bad LAZ: chunk table at " + std::to_string(table_offset) + " is truncated");
    } catch (const detail::LazCorrupt& e) {
      Fail(file, "bad LAZ: " + e.what + " (chunk table at " + std::to_string(table_offset) + ")");
    }
    if (!chunks.empty() && chunks.back().offset + chunks.back().bytes > static_cast<std::uint64_t>(table_offset))
      Fail(file, "bad LAZ: chunks run past the chunk table at " + std::to_string(table_offset) +
                     " (wrong chunk table or truncated file)");
  }
};

LazReader::LazReader(const fs::path& file, const LazReadConfig& config) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.file = file;
  d.config = config;
  std::uint64_t file_size = 0;
  const std::string head = detail::ReadLasHead(file, file_size);
  const detail::LasLayout layout = detail::ParseLasHeader(head, file_size, file);
  if (!layout.compressed) Fail(file, "not LAZ: the point format byte has no compression bit");
  d.header = layout.info;
  d.vlr = detail::ParseLazVlr(head, layout.header_size, layout.vlr_count, layout.point_offset, d.header.point_format,
                              d.header.record_length, file);
  d.in.open(file, std::ios::binary);
  if (!d.in) Fail(file, "cannot open LAZ file");
  if (d.header.point_count > 0) d.ReadChunkTable(layout, file_size);
}

LazReader::~LazReader() = default;
LazReader::LazReader(LazReader&&) noexcept = default;
LazReader& LazReader::operator=(LazReader&&) noexcept = default;

const LasHeaderInfo& LazReader::header() const { return impl_->header; }
std::uint64_t LazReader::chunk_count() const { return impl_->chunks.size(); }
std::uint64_t LazReader::largest_chunk_points() const {
  std::uint64_t most = 0;
  for (const auto& c : impl_->chunks) most = std::max(most, c.point_count);
  return most;
}
size_t LazReader::chunks_per_batch() const {
  const LazReadConfig& c = impl_->config;
  return c.chunks_per_batch > 0 ? c.chunks_per_batch : 2 * static_cast<size_t>(ThreadCount(c.num_threads));
}

bool LazReader::Next(std::string& records) {
  Impl& d = *impl_;
  records.clear();
  if (d.next_chunk >= d.chunks.size()) return false;
  const int threads = ThreadCount(d.config.num_threads);
  const size_t batch = chunks_per_batch();
  const size_t begin = d.next_chunk, end = std::min(d.chunks.size(), begin + batch);
  d.next_chunk = end;

  // The batch's chunks are contiguous in the file: one read, then independent decodes.
  const auto& first = d.chunks[begin];
  const auto& last = d.chunks[end - 1];
  d.compressed = d.ReadAt(first.offset, last.offset + last.bytes - first.offset, "compressed chunks");
  const size_t record = static_cast<size_t>(d.header.record_length);
  records.resize(static_cast<size_t>(last.first_point + last.point_count - first.first_point) * record);
  std::vector<std::string> errors(end - begin);
  const auto* base = reinterpret_cast<const unsigned char*>(d.compressed.data());
  auto* out = reinterpret_cast<unsigned char*>(records.data());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (std::ptrdiff_t c = static_cast<std::ptrdiff_t>(begin); c < static_cast<std::ptrdiff_t>(end); ++c) {
    const auto& chunk = d.chunks[static_cast<size_t>(c)];
    detail::LazBytes bytes{base + (chunk.offset - first.offset), base + (chunk.offset - first.offset) + chunk.bytes};
    unsigned char* target = out + (chunk.first_point - first.first_point) * record;
    std::string& error = errors[static_cast<size_t>(c) - begin];
    try {
      if (d.vlr.layered())
        detail::DecodeLayeredChunk(d.vlr, bytes, static_cast<size_t>(chunk.point_count), target);
      else
        detail::DecodePointwiseChunk(d.vlr, bytes, static_cast<size_t>(chunk.point_count), target);
    } catch (const detail::LazOverrun&) {
      error = "truncated or corrupt: decoding ran past its " + std::to_string(chunk.bytes) + " bytes";
    } catch (const detail::LazCorrupt& e) {
      error = "corrupt: " + e.what;
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  // Report the first failing chunk, whichever thread saw it first, so the message is deterministic.
  for (size_t i = 0; i < errors.size(); ++i)
    if (!errors[i].empty())
      Fail(d.file, "LAZ chunk " + std::to_string(begin + i) + " of " + std::to_string(d.chunks.size()) + " (at byte " +
                       std::to_string(d.chunks[begin + i].offset) + ") " + errors[i]);
  return true;
}

}  // namespace voxfuse::io
