#include "laz_vlr.hpp"

#include "file_util.hpp"

#include <cstring>

namespace voxfuse::io::detail {
namespace {

const char* TypeName(std::uint16_t type) {
  switch (static_cast<LazItemType>(type)) {
    case LazItemType::kByte:
      return "BYTE";
    case LazItemType::kPoint10:
      return "POINT10";
    case LazItemType::kGpsTime11:
      return "GPSTIME11";
    case LazItemType::kRgb12:
      return "RGB12";
    case LazItemType::kWavePacket13:
      return "WAVEPACKET13";
    case LazItemType::kPoint14:
      return "POINT14";
    case LazItemType::kRgb14:
      return "RGB14";
    case LazItemType::kRgbNir14:
      return "RGBNIR14";
    case LazItemType::kWavePacket14:
      return "WAVEPACKET14";
    case LazItemType::kByte14:
      return "BYTE14";
  }
  return nullptr;
}

// Items this decoder implements, with the one version it decodes and the item size it requires (0: any, for
// the extra-bytes items whose size is the number of extra bytes).
struct Supported {
  LazItemType type;
  std::uint16_t version, size;
  bool layered;
};
constexpr Supported kSupported[] = {
    {LazItemType::kPoint10, 2, 20, false}, {LazItemType::kGpsTime11, 2, 8, false}, {LazItemType::kRgb12, 2, 6, false},
    {LazItemType::kByte, 2, 0, false},     {LazItemType::kPoint14, 3, 30, true},   {LazItemType::kRgb14, 3, 6, true},
    {LazItemType::kRgbNir14, 3, 8, true},  {LazItemType::kByte14, 3, 0, true},
};

}  // namespace

std::string LazItemName(const LazItem& item) {
  const char* name = TypeName(item.type);
  return (name ? std::string(name) : "unknown item type " + std::to_string(item.type)) + " v" +
         std::to_string(item.version);
}

LazVlr ParseLazVlr(const std::string& head, size_t header_size, size_t vlr_count, size_t point_offset, int point_format,
                   int record_length, const std::filesystem::path& file) {
  size_t at = header_size;
  const char* payload = nullptr;
  size_t payload_size = 0;
  for (size_t v = 0; v < vlr_count; ++v) {
    if (at + 54 > point_offset) Fail(file, "bad LAZ: VLR " + std::to_string(v) + " runs past the point data");
    const char* h = head.data() + at;
    const auto length = LoadAt<std::uint16_t>(h + 20);
    if (at + 54 + length > point_offset) Fail(file, "bad LAZ: VLR " + std::to_string(v) + " runs past the point data");
    if (std::strncmp(h + 2, "laszip encoded", 16) == 0 && LoadAt<std::uint16_t>(h + 18) == 22204) {
      payload = h + 54;
      payload_size = length;
    }
    at += 54 + length;
  }
  if (!payload) Fail(file, "bad LAZ: LAZ compressed point format but no LASzip VLR (\"laszip encoded\", 22204)");
  if (payload_size < 34) Fail(file, "bad LAZ: LASzip VLR of " + std::to_string(payload_size) + " bytes (< 34)");
  LazVlr vlr;
  vlr.compressor = LoadAt<std::uint16_t>(payload);
  const auto coder = LoadAt<std::uint16_t>(payload + 2);
  vlr.chunk_size = LoadAt<std::uint32_t>(payload + 12);
  const auto item_count = LoadAt<std::uint16_t>(payload + 32);
  if (payload_size < 34u + 6u * item_count)
    Fail(file, "bad LAZ: LASzip VLR lists " + std::to_string(item_count) + " items but holds " +
                   std::to_string(payload_size) + " bytes");
  if (coder != 0) Fail(file, "LAZ coder " + std::to_string(coder) + " is not supported (only arithmetic, 0)");
  if (vlr.compressor != 2 && vlr.compressor != 3)
    Fail(file, "LAZ compressor " + std::to_string(vlr.compressor) +
                   " is not supported (pointwise-chunked 2 and layered-chunked 3 are)");
  if (vlr.chunk_size == 0) Fail(file, "bad LAZ: chunk size 0 in the LASzip VLR");
  if (vlr.layered() != (point_format >= 6))
    Fail(file, std::string("bad LAZ: ") + (vlr.layered() ? "layered" : "pointwise") + " compressor for point format " +
                   std::to_string(point_format));
  int total = 0;
  for (size_t i = 0; i < item_count; ++i) {
    const char* p = payload + 34 + 6 * i;
    LazItem item{LoadAt<std::uint16_t>(p), LoadAt<std::uint16_t>(p + 2), LoadAt<std::uint16_t>(p + 4)};
    bool known = false;
    for (const Supported& s : kSupported) {
      if (static_cast<std::uint16_t>(s.type) != item.type) continue;
      if (s.version != item.version || s.layered != vlr.layered())
        Fail(file, "LAZ item " + LazItemName(item) + " is not supported by this decoder");
      if ((s.size != 0 && item.size != s.size) || item.size == 0)
        Fail(file, "bad LAZ: item " + LazItemName(item) + " of " + std::to_string(item.size) + " bytes");
      known = true;
    }
    if (!known) Fail(file, "LAZ item " + LazItemName(item) + " is not supported by this decoder");
    // The first item must be the point core; everything else extends it.
    const bool core = item.type == static_cast<std::uint16_t>(LazItemType::kPoint10) ||
                      item.type == static_cast<std::uint16_t>(LazItemType::kPoint14);
    if (core != (i == 0)) Fail(file, "bad LAZ: item " + LazItemName(item) + " at position " + std::to_string(i));
    total += item.size;
    vlr.items.push_back(item);
  }
  if (vlr.items.empty()) Fail(file, "bad LAZ: the LASzip VLR lists no items");
  if (total != record_length)
    Fail(file, "bad LAZ: LASzip items add up to " + std::to_string(total) + " bytes, records are " +
                   std::to_string(record_length));
  return vlr;
}

}  // namespace voxfuse::io::detail
