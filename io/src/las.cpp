#include <voxfuse/io/las.hpp>

#include "file_util.hpp"
#include "las_georef.hpp"

#include <cmath>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using detail::Fail;
using detail::LoadAt;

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

}  // namespace

LasCloud ReadLas(const fs::path& file, const LasReadConfig& config) {
  const std::string bytes = detail::ReadFileBytes(file, "LAS file");
  const char* b = bytes.data();
  if (bytes.size() < 4 || bytes.compare(0, 4, "LASF") != 0) Fail(file, "not a LAS file (no 'LASF' signature)");
  if (bytes.size() < 227) Fail(file, "truncated LAS header (" + std::to_string(bytes.size()) + " bytes)");
  LasCloud cloud;
  LasHeaderInfo& h = cloud.header;
  h.version_major = static_cast<unsigned char>(b[24]);
  h.version_minor = static_cast<unsigned char>(b[25]);
  h.system_identifier = FixedString(b + 26, 32);
  h.generating_software = FixedString(b + 58, 32);
  const auto header_size = LoadAt<std::uint16_t>(b + 94);
  const auto point_offset = LoadAt<std::uint32_t>(b + 96);
  const auto vlr_count = LoadAt<std::uint32_t>(b + 100);
  const auto raw_format = static_cast<unsigned char>(b[104]);
  h.record_length = LoadAt<std::uint16_t>(b + 105);
  const std::uint64_t legacy_count = LoadAt<std::uint32_t>(b + 107);
  if (h.version_major != 1 || h.version_minor > 4)
    Fail(file, "unsupported LAS version " + std::to_string(h.version_major) + "." + std::to_string(h.version_minor));
  if ((raw_format & 0xC0u) != 0 || detail::LowerExtension(file) == "laz")
    Fail(file, "LAZ compressed point data (point format byte " + std::to_string(raw_format) +
                   ") is not supported; decompress it first (e.g. laszip -i in.laz -o out.las)");
  h.point_format = raw_format;
  if (h.point_format > 10) Fail(file, "unknown LAS point data format " + std::to_string(h.point_format));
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
    if (header_size < 375 || bytes.size() < 375) Fail(file, "truncated LAS 1.4 header");
    const auto count64 = LoadAt<std::uint64_t>(b + 247);
    if (count64 != 0) {
      if (legacy_count != 0 && legacy_count != count64)
        Fail(file, "LAS header point counts disagree: legacy " + std::to_string(legacy_count) + ", 64-bit " +
                       std::to_string(count64));
      h.point_count = count64;
    }
  }
  if (point_offset < header_size || point_offset > bytes.size())
    Fail(file, "bad LAS header: offset to point data " + std::to_string(point_offset) + " outside the file");
  detail::ReadLasGeoreference(bytes, header_size, vlr_count, point_offset, file, h);

  const std::uint64_t available = (bytes.size() - point_offset) / static_cast<std::uint64_t>(h.record_length);
  if (available < h.point_count)
    Fail(file, "truncated LAS: header counts " + std::to_string(h.point_count) + " points, file holds " +
                   std::to_string(available) + " records");
  const size_t n = static_cast<size_t>(h.point_count);

  if (config.origin) {
    cloud.origin = *config.origin;
  } else if (h.bounds.min().allFinite() && n > 0) {
    cloud.origin = h.bounds.min().array().floor().matrix();
  }
  const bool modern = h.point_format >= 6;
  const bool gps = HasGpsTime(h.point_format), rgb = HasRgb(h.point_format);
  cloud.points.resize(n);
  cloud.classification.resize(n);
  cloud.intensity.resize(n);
  if (gps) cloud.gps_time.resize(n);
  if (rgb) cloud.colors.resize(n);
  // world = X * scale + offset; subtract the origin from the (exact) offset first to keep the digits.
  const Eigen::Vector3d shift = h.offset - cloud.origin;
  for (size_t i = 0; i < n; ++i) {
    const char* r = b + point_offset + i * static_cast<size_t>(h.record_length);
    for (int a = 0; a < 3; ++a) cloud.points[i][a] = LoadAt<std::int32_t>(r + 4 * a) * h.scale[a] + shift[a];
    cloud.intensity[i] = LoadAt<std::uint16_t>(r + 12);
    cloud.classification[i] = modern ? static_cast<std::uint8_t>(r[16]) : static_cast<std::uint8_t>(r[15] & 0x1f);
    if (gps) cloud.gps_time[i] = LoadAt<double>(r + (modern ? 22 : 20));
    if (rgb) {
      const char* c = r + RgbOffset(h.point_format);
      // LAS colours are 16-bit; 8-bit writers leave the high byte zero, so scale by the observed range below.
      cloud.colors[i] =
          Eigen::Vector3f(LoadAt<std::uint16_t>(c), LoadAt<std::uint16_t>(c + 2), LoadAt<std::uint16_t>(c + 4));
    }
  }
  if (rgb) {
    float max_value = 0.0f;
    for (const auto& c : cloud.colors) max_value = std::max(max_value, c.maxCoeff());
    const float full = max_value > 255.0f ? 65535.0f : 255.0f;
    for (auto& c : cloud.colors) c /= full;
  }
  return cloud;
}

}  // namespace voxfuse::io
