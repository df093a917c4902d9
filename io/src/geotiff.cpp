#include <voxfuse/io/geotiff.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/io/atomic_file.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

namespace voxfuse::io {
namespace {

enum TiffType : std::uint16_t { kAscii = 2, kShort = 3, kLong = 4, kDouble = 12 };

// GeoTIFF 1.0 key ids and codes (OGC 19-008r4, section 7).
constexpr std::uint16_t kGTModelType = 1024, kGTRasterType = 1025, kGTCitation = 1026, kProjectedCSType = 3072,
                        kProjLinearUnits = 3076;
constexpr std::uint16_t kModelTypeProjected = 1, kRasterPixelIsArea = 1, kUserDefined = 32767;

struct Entry {
  std::uint16_t tag;
  std::uint16_t type;
  std::uint32_t count;
  std::string bytes;  ///< little-endian values
};

void PutU16(std::string& s, std::uint16_t v) {
  s.push_back(static_cast<char>(v & 0xff));
  s.push_back(static_cast<char>(v >> 8));
}
void PutU32(std::string& s, std::uint32_t v) {
  for (int b = 0; b < 4; ++b) s.push_back(static_cast<char>((v >> (8 * b)) & 0xff));
}
void PutF64(std::string& s, double v) {
  std::uint64_t u;
  std::memcpy(&u, &v, 8);
  for (int b = 0; b < 8; ++b) s.push_back(static_cast<char>((u >> (8 * b)) & 0xff));
}
void PutF32(std::string& s, float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  PutU32(s, u);
}

Entry Shorts(std::uint16_t tag, const std::vector<std::uint16_t>& v) {
  Entry e{tag, kShort, static_cast<std::uint32_t>(v.size()), {}};
  for (auto x : v) PutU16(e.bytes, x);
  return e;
}
Entry Longs(std::uint16_t tag, const std::vector<std::uint32_t>& v) {
  Entry e{tag, kLong, static_cast<std::uint32_t>(v.size()), {}};
  for (auto x : v) PutU32(e.bytes, x);
  return e;
}
Entry Doubles(std::uint16_t tag, const std::vector<double>& v) {
  Entry e{tag, kDouble, static_cast<std::uint32_t>(v.size()), {}};
  for (auto x : v) PutF64(e.bytes, x);
  return e;
}
Entry Ascii(std::uint16_t tag, const std::string& text) {
  Entry e{tag, kAscii, static_cast<std::uint32_t>(text.size() + 1), text};
  e.bytes.push_back('\0');
  return e;
}

std::uint16_t LinearUnitCode(const std::string& unit, const std::filesystem::path& file) {
  if (unit == "m" || unit == "metre" || unit == "meter") return 9001;
  if (unit == "ft" || unit == "foot") return 9002;
  if (unit == "us-ft" || unit == "US survey foot" || unit == "ftUS") return 9003;
  throw Error(file.string() + ": unknown linear unit '" + unit + "' (use m, ft or us-ft)");
}

std::string FormatNoData(float nodata) {
  std::ostringstream os;
  os.precision(9);
  os << nodata;
  return os.str();
}

}  // namespace

void WriteGeoTiff(const std::filesystem::path& file, const GeoRaster& r) {
  const std::string name = file.string();
  Require(r.width > 0 && r.height > 0, name + ": GeoTIFF raster must not be empty");
  Require(!r.bands.empty() && r.bands.size() < 16, name + ": GeoTIFF needs 1 to 15 bands");
  const size_t pixels = static_cast<size_t>(r.width) * r.height;
  for (const auto& b : r.bands) Require(b.size() == pixels, name + ": a band has the wrong number of pixels");
  Require(std::isfinite(r.top_left_x) && std::isfinite(r.top_left_y) && r.pixel_size_x > 0 && r.pixel_size_y > 0,
          name + ": GeoTIFF origin must be finite and pixel sizes positive");
  Require(pixels * 4 * r.bands.size() < (std::uint64_t{1} << 31), name + ": raster too large for a classic TIFF");
  const std::uint16_t unit = LinearUnitCode(r.linear_unit, file);
  const auto spp = static_cast<std::uint16_t>(r.bands.size());
  const std::uint32_t row_bytes = static_cast<std::uint32_t>(r.width) * 4;
  const std::uint32_t rows_per_strip = std::max<std::uint32_t>(1, std::min<std::uint32_t>(r.height, 65536 / row_bytes));
  const std::uint32_t strips = (static_cast<std::uint32_t>(r.height) + rows_per_strip - 1) / rows_per_strip;

  std::string out = "II";
  PutU16(out, 42);
  PutU32(out, 0);  // IFD offset, patched below
  std::vector<std::uint32_t> offsets, counts;
  for (const auto& band : r.bands) {  // PlanarConfiguration 2: all strips of band 1, then band 2, ...
    for (std::uint32_t s = 0; s < strips; ++s) {
      const std::uint32_t row0 = s * rows_per_strip;
      const std::uint32_t rows = std::min<std::uint32_t>(rows_per_strip, r.height - row0);
      offsets.push_back(static_cast<std::uint32_t>(out.size()));
      counts.push_back(rows * row_bytes);
      for (size_t q = static_cast<size_t>(row0) * r.width; q < static_cast<size_t>(row0 + rows) * r.width; ++q)
        PutF32(out, band[q]);
    }
  }
  const std::uint16_t epsg = r.epsg > 0 && r.epsg < 32767 ? static_cast<std::uint16_t>(r.epsg) : kUserDefined;
  const std::string citation = r.citation + "|";  // GeoTIFF ASCII params end each string with '|'
  const std::vector<std::uint16_t> geokeys = {1,
                                              1,
                                              0,
                                              5,  // version 1.1.0, 5 keys (sorted by id)
                                              kGTModelType,
                                              0,
                                              1,
                                              kModelTypeProjected,
                                              kGTRasterType,
                                              0,
                                              1,
                                              kRasterPixelIsArea,
                                              kGTCitation,
                                              34737,
                                              static_cast<std::uint16_t>(citation.size() - 1),
                                              0,
                                              kProjectedCSType,
                                              0,
                                              1,
                                              epsg,
                                              kProjLinearUnits,
                                              0,
                                              1,
                                              unit};
  std::vector<Entry> entries = {
      Longs(256, {static_cast<std::uint32_t>(r.width)}),
      Longs(257, {static_cast<std::uint32_t>(r.height)}),
      Shorts(258, std::vector<std::uint16_t>(spp, 32)),
      Shorts(259, {1}),  // no compression
      Shorts(262, {1}),  // BlackIsZero
      Longs(273, offsets),
      Shorts(277, {spp}),
      Longs(278, {rows_per_strip}),
      Longs(279, counts),
      Shorts(284, {2}),                                 // planar
      Shorts(339, std::vector<std::uint16_t>(spp, 3)),  // IEEE float
      Doubles(33550, {r.pixel_size_x, r.pixel_size_y, 0.0}),
      Doubles(33922, {0.0, 0.0, 0.0, r.top_left_x, r.top_left_y, 0.0}),
      Shorts(34735, geokeys),
      Ascii(34737, citation),
      Ascii(42113, FormatNoData(r.nodata)),
  };
  if (spp > 1) entries.push_back(Shorts(338, std::vector<std::uint16_t>(spp - 1, 0)));  // extra samples: unspecified
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.tag < b.tag; });

  if (out.size() % 2) out.push_back('\0');
  const auto ifd = static_cast<std::uint32_t>(out.size());
  for (int b = 0; b < 4; ++b) out[4 + b] = static_cast<char>((ifd >> (8 * b)) & 0xff);
  std::uint32_t extra = ifd + 2 + 12 * static_cast<std::uint32_t>(entries.size()) + 4;
  std::string tail;
  PutU16(out, static_cast<std::uint16_t>(entries.size()));
  for (const Entry& e : entries) {
    PutU16(out, e.tag);
    PutU16(out, e.type);
    PutU32(out, e.count);
    if (e.bytes.size() <= 4) {
      std::string inline_value = e.bytes;
      inline_value.resize(4, '\0');
      out += inline_value;
    } else {
      PutU32(out, extra + static_cast<std::uint32_t>(tail.size()));
      tail += e.bytes;
      if (tail.size() % 2) tail.push_back('\0');  // values start on a word boundary
    }
  }
  PutU32(out, 0);  // no further IFD
  out += tail;
  WriteFileAtomically(file, out);
}

}  // namespace voxfuse::io
