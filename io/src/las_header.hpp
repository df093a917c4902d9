// Internal: the LAS public header block and point records, shared by the LAS and LAZ readers.
#pragma once

#include <voxfuse/io/las.hpp>

#include <cstdint>
#include <filesystem>
#include <string>

namespace voxfuse::io::detail {

struct LasLayout {
  LasHeaderInfo info;       ///< point_format without the compression bits
  size_t header_size = 0;   ///< bytes of the public header block
  size_t point_offset = 0;  ///< file offset of the point data
  size_t vlr_count = 0;
  bool compressed = false;  ///< point format byte bit 7 (LAZ)
};

/// Bytes [0, point offset) of a LAS/LAZ file (header and VLRs): all the readers need before the points.
/// `file_size` receives the file's size. @throw voxfuse::Error naming the file (missing, too short).
std::string ReadLasHead(const std::filesystem::path& file, std::uint64_t& file_size);

/// Parses and checks the public header block and the georeferencing VLRs in `head` (at least the bytes before the
/// point data). @throw voxfuse::Error naming the file for anything ReadLas documents, except truncated points.
LasLayout ParseLasHeader(const std::string& head, std::uint64_t file_size, const std::filesystem::path& file);

/// Sizes the per-point arrays of `cloud` for `n` points of `info`'s format and sets its origin.
void PrepareLasCloud(const LasHeaderInfo& info, size_t n, const LasReadConfig& config, LasCloud& cloud);

/// Converts `n` records (info.record_length bytes each) into cloud entries [first, first + n).
void ConvertLasRecords(const char* records, size_t n, size_t first, LasCloud& cloud);

/// Scales 16-bit (or 8-bit-in-16) colours to [0, 1]; call once after every record was converted.
void NormaliseLasColours(LasCloud& cloud);

}  // namespace voxfuse::io::detail
