#include "las_header.hpp"

#include "file_util.hpp"
#include "las_georef.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>

namespace voxfuse::io::detail {
namespace {

namespace fs = std::filesystem;

// Minimum record size per point data format 0-10 (LAS 1.4 R15, table 7 onwards).
constexpr int kMinRecord[] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};

std::string FixedString(const char* p, size_t n) {
  std::string s(p, n);
  const size_t end = s.find('\0');
  if (end != std::string::npos) s.resize(end);
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

bool HasGpsTime(int format) { return format == 1 || format >= 3; }
bool HasRgb(int format) {
  return format == 2 || format == 3 || format == 5 || format == 7 || format == 8 || format == 10;
}
// Byte offset of RGB inside a record.
int RgbOffset(int format) { return format == 2 ? 20 : format == 3 || format == 5 ? 28 : 30; }

// True when a VLR with user id "laszip encoded" and record id 22204 lies in [header_size, point_offset).
// ParseLazVlr checks its content; here it only decides whether a format byte with bit 0x80 means LAZ.
bool HasLaszipVlr(const std::string& bytes, const LasLayout& layout, std::uint64_t file_size) {
  const size_t end = std::min<std::uint64_t>({layout.point_offset, bytes.size(), file_size});
  size_t at = layout.header_size;
  for (size_t v = 0; v < layout.vlr_count && at + 54 <= end; ++v) {
    const char* h = bytes.data() + at;
    if (std::strncmp(h + 2, "laszip encoded", 16) == 0 && LoadAt<std::uint16_t>(h + 18) == 22204) return true;
    at += 54 + static_cast<size_t>(LoadAt<std::uint16_t>(h + 20));
  }
  return false;
}

}  // namespace

std::string ReadLasHead(const fs::path& file, std::uint64_t& file_size) {
  RequireRegularFile(file, "LAS file");
  std::ifstream in(file, std::ios::binary);
  if (!in) Fail(file, "cannot open LAS file");
  file_size = fs::file_size(file);
  // The header is at most 375 bytes (LAS 1.4); its offset-to-point-data field says how much more to read.
  std::string head(static_cast<size_t>(std::min<std::uint64_t>(file_size, 375)), '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  if (head.size() >= 100) {
    const auto point_offset = std::min<std::uint64_t>(LoadAt<std::uint32_t>(head.data() + 96), file_size);
    if (point_offset > head.size()) {
      const size_t have = head.size();
      head.resize(static_cast<size_t>(point_offset));
      in.read(head.data() + have, static_cast<std::streamsize>(head.size() - have));
    }
  }
  if (!in) Fail(file, "cannot read the LAS header");
  return head;
}

LasLayout ParseLasHeader(const std::string& bytes, std::uint64_t file_size, const fs::path& file) {
  const char* b = bytes.data();
  if (bytes.size() < 4 || bytes.compare(0, 4, "LASF") != 0) Fail(file, "not a LAS file (no 'LASF' signature)");
  if (bytes.size() < 227) Fail(file, "truncated LAS header (" + std::to_string(bytes.size()) + " bytes)");
  LasLayout layout;
  LasHeaderInfo& h = layout.info;
  h.version_major = static_cast<unsigned char>(b[24]);
  h.version_minor = static_cast<unsigned char>(b[25]);
  h.system_identifier = FixedString(b + 26, 32);
  h.generating_software = FixedString(b + 58, 32);
  layout.header_size = LoadAt<std::uint16_t>(b + 94);
  layout.point_offset = LoadAt<std::uint32_t>(b + 96);
  layout.vlr_count = LoadAt<std::uint32_t>(b + 100);
  const auto raw_format = static_cast<unsigned char>(b[104]);
  h.record_length = LoadAt<std::uint16_t>(b + 105);
  const std::uint64_t legacy_count = LoadAt<std::uint32_t>(b + 107);
  if (h.version_major != 1 || h.version_minor > 4)
    Fail(file, "unsupported LAS version " + std::to_string(h.version_major) + "." + std::to_string(h.version_minor));
  // LAZ is exactly a known format 0-10 with bit 0x80 set and a LASzip VLR; every other byte is unknown (e.g. 99
  // is not "compressed" just because bit 6 happens to be set).
  const unsigned low_format = raw_format & 0x7Fu;
  if (low_format > 10 || ((raw_format & 0x80u) != 0 && !HasLaszipVlr(bytes, layout, file_size)))
    Fail(file, "unknown or unsupported LAS point data format " + std::to_string(raw_format) + " (format byte " +
                   std::to_string(raw_format) +
                   ((raw_format & 0x80u) != 0 && low_format <= 10
                        ? ": bit 0x80 marks LAZ compression, but the file has no LASzip VLR)"
                        : "; LAS defines formats 0-10, LAZ the same with bit 0x80 set)"));
  layout.compressed = (raw_format & 0x80u) != 0;
  if (!layout.compressed && LowerExtension(file) == "laz")
    Fail(file, "a .laz file with uncompressed point data (format byte " + std::to_string(raw_format) +
                   ") is not supported; rename it to .las");
  h.point_format = static_cast<int>(low_format);
  if (h.record_length < kMinRecord[h.point_format])
    Fail(file, "point record length " + std::to_string(h.record_length) + " is shorter than format " +
                   std::to_string(h.point_format) + " needs (" + std::to_string(kMinRecord[h.point_format]) + ")");
  for (int a = 0; a < 3; ++a) {
    h.scale[a] = LoadAt<double>(b + 131 + 8 * a);
    h.offset[a] = LoadAt<double>(b + 155 + 8 * a);
    h.bounds.max()[a] = LoadAt<double>(b + 179 + 16 * a);
    h.bounds.min()[a] = LoadAt<double>(b + 187 + 16 * a);
  }
  if (!h.scale.allFinite() || (h.scale.array() == 0.0).any() || !h.offset.allFinite())
    Fail(file, "bad LAS header: scale factors must be finite and non-zero");
  h.point_count = legacy_count;
  if (h.version_minor >= 4) {
    if (layout.header_size < 375 || bytes.size() < 375) Fail(file, "truncated LAS 1.4 header");
    const auto count64 = LoadAt<std::uint64_t>(b + 247);
    if (count64 != 0) {
      if (legacy_count != 0 && legacy_count != count64)
        Fail(file, "LAS header point counts disagree: legacy " + std::to_string(legacy_count) + ", 64-bit " +
                       std::to_string(count64));
      h.point_count = count64;
    }
  }
  if (layout.point_offset < layout.header_size || layout.point_offset > file_size || layout.point_offset > bytes.size())
    Fail(file, "bad LAS header: offset to point data " + std::to_string(layout.point_offset) + " outside the file");
  ReadLasGeoreference(bytes, layout.header_size, layout.vlr_count, layout.point_offset, file, h);
  return layout;
}

void PrepareLasCloud(const LasHeaderInfo& h, size_t n, const LasReadConfig& config, LasCloud& cloud) {
  cloud.header = h;
  if (config.origin) {
    cloud.origin = *config.origin;
  } else if (h.bounds.min().allFinite() && n > 0) {
    cloud.origin = h.bounds.min().array().floor().matrix();
  }
  cloud.points.resize(n);
  cloud.classification.resize(n);
  cloud.intensity.resize(n);
  if (HasGpsTime(h.point_format)) cloud.gps_time.resize(n);
  if (HasRgb(h.point_format)) cloud.colors.resize(n);
}

void ConvertLasRecords(const char* records, size_t n, size_t first, LasCloud& cloud) {
  const LasHeaderInfo& h = cloud.header;
  const bool modern = h.point_format >= 6;
  const bool gps = HasGpsTime(h.point_format), rgb = HasRgb(h.point_format);
  const int rgb_offset = RgbOffset(h.point_format);
  // world = X * scale + offset; subtract the origin from the (exact) offset first to keep the digits.
  const Eigen::Vector3d shift = h.offset - cloud.origin;
  for (size_t k = 0; k < n; ++k) {
    const size_t i = first + k;
    const char* r = records + k * static_cast<size_t>(h.record_length);
    for (int a = 0; a < 3; ++a) cloud.points[i][a] = LoadAt<std::int32_t>(r + 4 * a) * h.scale[a] + shift[a];
    cloud.intensity[i] = LoadAt<std::uint16_t>(r + 12);
    cloud.classification[i] = modern ? static_cast<std::uint8_t>(r[16]) : static_cast<std::uint8_t>(r[15] & 0x1f);
    if (gps) cloud.gps_time[i] = LoadAt<double>(r + (modern ? 22 : 20));
    if (rgb) {
      const char* c = r + rgb_offset;
      cloud.colors[i] =
          Eigen::Vector3f(LoadAt<std::uint16_t>(c), LoadAt<std::uint16_t>(c + 2), LoadAt<std::uint16_t>(c + 4));
    }
  }
}

void NormaliseLasColours(LasCloud& cloud) {
  // LAS colours are 16-bit; 8-bit writers leave the high byte zero, so scale by the observed range.
  float max_value = 0.0f;
  for (const auto& c : cloud.colors) max_value = std::max(max_value, c.maxCoeff());
  const float full = max_value > 255.0f ? 65535.0f : 255.0f;
  for (auto& c : cloud.colors) c /= full;
}

}  // namespace voxfuse::io::detail
