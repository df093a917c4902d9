#include "las_georef.hpp"

#include "file_util.hpp"

#include <cctype>
#include <cstdlib>

namespace voxfuse::io::detail {
namespace {

constexpr int kProjectedCsKey = 3072;
constexpr int kProjLinearUnitsKey = 3076;
constexpr int kVerticalUnitsKey = 4099;

// End of the bracketed node starting at `open` (index of '['), honouring quoted strings.
size_t MatchingBracket(const std::string& s, size_t open) {
  int depth = 0;
  bool quoted = false;
  for (size_t i = open; i < s.size(); ++i) {
    if (s[i] == '"') quoted = !quoted;
    if (quoted) continue;
    if (s[i] == '[' || s[i] == '(') ++depth;
    if (s[i] == ']' || s[i] == ')') {
      if (--depth == 0) return i;
    }
  }
  return std::string::npos;
}

// Last UNIT / LENGTHUNIT that is a direct child of the node [open, close].
std::optional<LasUnit> DirectChildUnit(const std::string& s, size_t open, size_t close) {
  std::optional<LasUnit> unit;
  int depth = 0;
  bool quoted = false;
  for (size_t i = open; i < close; ++i) {
    if (s[i] == '"') quoted = !quoted;
    if (quoted) continue;
    if (s[i] == '[' || s[i] == '(') ++depth;
    if (s[i] == ']' || s[i] == ')') --depth;
    if (depth != 1 || !std::isalpha(static_cast<unsigned char>(s[i])) ||
        (i > 0 && std::isalpha(static_cast<unsigned char>(s[i - 1]))))
      continue;
    for (const char* keyword : {"UNIT[", "LENGTHUNIT["}) {
      const size_t len = std::char_traits<char>::length(keyword);
      if (s.compare(i, len, keyword) != 0) continue;
      const size_t q1 = s.find('"', i + len), q2 = q1 == std::string::npos ? q1 : s.find('"', q1 + 1);
      const size_t comma = q2 == std::string::npos ? q2 : s.find(',', q2);
      if (comma == std::string::npos) continue;
      LasUnit u;
      u.name = s.substr(q1 + 1, q2 - q1 - 1);
      u.metres_per_unit = std::strtod(s.c_str() + comma + 1, nullptr);
      if (u.metres_per_unit > 0.0) unit = u;
    }
  }
  return unit;
}

}  // namespace

std::optional<LasUnit> UnitFromEpsg(int code) {
  switch (code) {
    case 9001:
      return LasUnit{"metre", 1.0};
    case 9002:
      return LasUnit{"foot", 0.3048};
    case 9003:
      return LasUnit{"US survey foot", 1200.0 / 3937.0};
    case 9036:
      return LasUnit{"kilometre", 1000.0};
    default:
      return std::nullopt;
  }
}

std::optional<LasUnit> UnitFromWkt(const std::string& wkt, bool vertical) {
  const char* const* keys;
  static const char* kHorizontal[] = {"PROJCS[", "PROJCRS[", nullptr};
  static const char* kVertical[] = {"VERT_CS[", "VERTCRS[", nullptr};
  keys = vertical ? kVertical : kHorizontal;
  for (; *keys; ++keys) {
    const size_t start = wkt.find(*keys);
    if (start == std::string::npos) continue;
    const size_t open = wkt.find('[', start);
    const size_t close = MatchingBracket(wkt, open);
    if (close == std::string::npos) continue;
    if (auto unit = DirectChildUnit(wkt, open, close)) return unit;
  }
  return std::nullopt;
}

void ReadLasGeoreference(const std::string& bytes, size_t header_size, size_t vlr_count, size_t point_offset,
                         const std::filesystem::path& file, LasHeaderInfo& h) {
  constexpr size_t kVlrHeader = 54;
  size_t pos = header_size;
  std::optional<LasUnit> wkt_horizontal, wkt_vertical;
  for (size_t v = 0; v < vlr_count; ++v) {
    if (pos + kVlrHeader > point_offset) Fail(file, "bad LAS: VLR " + std::to_string(v) + " runs into the point data");
    const char* r = bytes.data() + pos;
    std::string user(r + 2, 16);
    user.resize(user.find('\0') == std::string::npos ? 16 : user.find('\0'));
    const auto record_id = LoadAt<std::uint16_t>(r + 18);
    const auto length = LoadAt<std::uint16_t>(r + 20);
    if (pos + kVlrHeader + length > point_offset)
      Fail(file, "bad LAS: VLR " + std::to_string(v) + " (" + user + ") runs into the point data");
    const char* data = r + kVlrHeader;
    if (user == "LASF_Projection" && record_id == 34735 && length >= 8) {
      h.has_geotiff_keys = true;
      const size_t keys = LoadAt<std::uint16_t>(data + 6);
      for (size_t k = 0; k < keys && 8 + 8 * (k + 1) <= length; ++k) {
        const char* key = data + 8 + 8 * k;
        const int id = LoadAt<std::uint16_t>(key), location = LoadAt<std::uint16_t>(key + 2);
        const int value = LoadAt<std::uint16_t>(key + 6);
        if (location != 0) continue;  // value stored elsewhere (doubles / ASCII params): not a code
        if (id == kProjectedCsKey) h.epsg = value;
        if (id == kProjLinearUnitsKey) h.horizontal_unit = UnitFromEpsg(value);
        if (id == kVerticalUnitsKey) h.vertical_unit = UnitFromEpsg(value);
      }
    } else if (user == "LASF_Projection" && record_id == 2112) {
      h.has_wkt = true;
      const std::string wkt(data, length);
      wkt_horizontal = UnitFromWkt(wkt, false);
      wkt_vertical = UnitFromWkt(wkt, true);
    }
    pos += kVlrHeader + length;
  }
  if (!h.horizontal_unit) h.horizontal_unit = wkt_horizontal;
  if (!h.vertical_unit) h.vertical_unit = wkt_vertical;
}

}  // namespace voxfuse::io::detail
