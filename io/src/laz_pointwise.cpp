// Pointwise-chunked LAZ (point formats 0-5): each chunk is the first record raw, then one arithmetic-coded
// stream in which every item of every following point is coded against the previous point (item versions 2).
#include "laz_chunk.hpp"

#include <algorithm>
#include <cstring>
#include <iterator>
#include <optional>

namespace voxfuse::io::detail {
namespace {

// Return-map and return-level contexts of POINT10, indexed [number of returns][return number] (3-bit fields).
constexpr std::uint8_t kReturnMap[8][8] = {{15, 14, 13, 12, 11, 10, 9, 8},  {14, 0, 1, 3, 6, 10, 10, 9},
                                           {13, 1, 2, 4, 7, 11, 11, 10},    {12, 3, 4, 5, 8, 12, 12, 11},
                                           {11, 6, 7, 8, 9, 13, 13, 12},    {10, 10, 11, 12, 13, 14, 14, 13},
                                           {9, 10, 11, 12, 13, 14, 15, 14}, {8, 9, 10, 11, 12, 13, 14, 15}};
constexpr std::uint8_t kReturnLevel[8][8] = {
    {0, 1, 2, 3, 4, 5, 6, 7}, {1, 0, 1, 2, 3, 4, 5, 6}, {2, 1, 0, 1, 2, 3, 4, 5}, {3, 2, 1, 0, 1, 2, 3, 4},
    {4, 3, 2, 1, 0, 1, 2, 3}, {5, 4, 3, 2, 1, 0, 1, 2}, {6, 5, 4, 3, 2, 1, 0, 1}, {7, 6, 5, 4, 3, 2, 1, 0}};

template <typename T>
T Get(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}
template <typename T>
void Put(unsigned char* p, T v) {
  std::memcpy(p, &v, sizeof(T));
}

// Each item decoder's Read() writes the item's bytes of the next record; the chunk loop below is a template over
// the item set, so the calls inline (no per-item virtual call per point).

// POINT10 v2: x y z (int32), intensity, return byte, classification, scan angle rank, user data, point source.
class Point10 {
 public:
  explicit Point10(const unsigned char* first) { Reset(first); }
  /// The state at the start of a chunk whose first record is `first`, reusing the models' buffers.
  void Reset(const unsigned char* first) {
    std::memcpy(last_, first, 20);
    Put<std::uint16_t>(last_ + 12, 0);
    std::fill(std::begin(last_intensity_), std::end(last_intensity_), static_cast<std::uint16_t>(0));
    std::fill(std::begin(last_height_), std::end(last_height_), 0);
    std::fill(std::begin(median_x_), std::end(median_x_), LazMedian5{});
    std::fill(std::begin(median_y_), std::end(median_y_), LazMedian5{});
    m_changed_.Reset();
    ic_intensity_.Reset();
    for (auto& m : m_scan_angle_) m.Reset();
    ic_source_.Reset();
    m_bit_byte_.Reset();
    m_classification_.Reset();
    m_user_data_.Reset();
    ic_dx_.Reset();
    ic_dy_.Reset();
    ic_z_.Reset();
  }

  void Read(LazDecoder& dec, unsigned char* out) {
    const std::uint32_t changed = dec.DecodeSymbol(m_changed_);
    std::uint32_t r, n, m, l;
    if (changed != 0) {
      if (changed & 32) last_[14] = static_cast<unsigned char>(dec.DecodeSymbol(m_bit_byte_[last_[14]]));
      r = last_[14] & 7u;
      n = (last_[14] >> 3) & 7u;
      m = kReturnMap[n][r];
      l = kReturnLevel[n][r];
      if (changed & 16) {
        last_intensity_[m] = static_cast<std::uint16_t>(ic_intensity_.Decode(dec, last_intensity_[m], m < 3 ? m : 3));
      }
      Put<std::uint16_t>(last_ + 12, last_intensity_[m]);
      if (changed & 8) last_[15] = static_cast<unsigned char>(dec.DecodeSymbol(m_classification_[last_[15]]));
      if (changed & 4) {
        const int scan_direction = (last_[14] >> 6) & 1;
        const int delta = static_cast<int>(dec.DecodeSymbol(m_scan_angle_[scan_direction]));
        last_[16] = U8Fold(delta + last_[16]);
      }
      if (changed & 2) last_[17] = static_cast<unsigned char>(dec.DecodeSymbol(m_user_data_[last_[17]]));
      if (changed & 1)
        Put<std::uint16_t>(last_ + 18,
                           static_cast<std::uint16_t>(ic_source_.Decode(dec, Get<std::uint16_t>(last_ + 18))));
    } else {
      r = last_[14] & 7u;
      n = (last_[14] >> 3) & 7u;
      m = kReturnMap[n][r];
      l = kReturnLevel[n][r];
    }
    // x and y: the difference to the previous point, predicted by the median of recent differences of the same
    // return map; z: predicted by the last z of the same return level. The k of one coordinate picks the
    // context of the next (a big jump in x suggests one in y).
    const std::int32_t dx = ic_dx_.Decode(dec, median_x_[m].Get(), n == 1);
    Put<std::int32_t>(last_, static_cast<std::int32_t>(static_cast<std::uint32_t>(Get<std::int32_t>(last_)) + dx));
    median_x_[m].Add(dx);
    std::uint32_t k_bits = ic_dx_.k();
    const std::int32_t dy = ic_dy_.Decode(dec, median_y_[m].Get(), (n == 1) + (k_bits < 20 ? k_bits & ~1u : 20));
    Put<std::int32_t>(last_ + 4,
                      static_cast<std::int32_t>(static_cast<std::uint32_t>(Get<std::int32_t>(last_ + 4)) + dy));
    median_y_[m].Add(dy);
    k_bits = (ic_dx_.k() + ic_dy_.k()) / 2;
    last_height_[l] = ic_z_.Decode(dec, last_height_[l], (n == 1) + (k_bits < 18 ? k_bits & ~1u : 18));
    Put<std::int32_t>(last_ + 8, last_height_[l]);
    std::memcpy(out, last_, 20);
  }

 private:
  unsigned char last_[20];
  std::uint16_t last_intensity_[16] = {};
  std::int32_t last_height_[8] = {};
  LazMedian5 median_x_[16], median_y_[16];
  LazSymbolModel m_changed_{64};
  LazIntegerDecoder ic_intensity_{16, 4};
  LazSymbolModel m_scan_angle_[2] = {LazSymbolModel(256), LazSymbolModel(256)};
  LazIntegerDecoder ic_source_{16};
  LazLazyModels m_bit_byte_{256, 256}, m_classification_{256, 256}, m_user_data_{256, 256};
  LazIntegerDecoder ic_dx_{32, 2}, ic_dy_{32, 22}, ic_z_{32, 20};
};

// GPSTIME11 v2: up to four interleaved time sequences
// (e.g. two scanners), each predicted as a multiple of its last difference.
class GpsTime11 {
 public:
  static constexpr int kMulti = 500, kMultiMinus = -10;
  static constexpr int kMultiUnchanged = kMulti - kMultiMinus + 1;  // 511
  static constexpr int kMultiCodeFull = kMulti - kMultiMinus + 2;   // 512
  static constexpr int kMultiTotal = kMulti - kMultiMinus + 6;      // 516

  explicit GpsTime11(const unsigned char* first) { Reset(first); }
  void Reset(const unsigned char* first) {
    last_ = next_ = 0;
    std::fill(std::begin(last_time_), std::end(last_time_), 0);
    std::memcpy(&last_time_[0], first, 8);
    std::fill(std::begin(last_diff_), std::end(last_diff_), 0);
    std::fill(std::begin(extreme_), std::end(extreme_), 0);
    m_multi_.Reset();
    m_0diff_.Reset();
    ic_.Reset();
  }

  void Read(LazDecoder& dec, unsigned char* out) {
    for (;;) {
      if (last_diff_[last_] == 0) {
        const std::uint32_t multi = dec.DecodeSymbol(m_0diff_);
        if (multi == 1) {
          last_diff_[last_] = ic_.Decode(dec, 0, 0);
          AddWrapping(last_time_[last_], last_diff_[last_]);
          extreme_[last_] = 0;
        } else if (multi == 2) {
          ReadFull(dec);
        } else if (multi > 2) {
          last_ = (last_ + multi - 2) & 3;
          continue;  // the switched-to sequence codes this point
        }
      } else {
        const int multi = static_cast<int>(dec.DecodeSymbol(m_multi_));
        if (multi == 1) {
          AddWrapping(last_time_[last_], ic_.Decode(dec, last_diff_[last_], 1));
          extreme_[last_] = 0;
        } else if (multi < kMultiUnchanged) {
          AddWrapping(last_time_[last_], MultipleDiff(dec, multi));
        } else if (multi == kMultiCodeFull) {
          ReadFull(dec);
        } else if (multi > kMultiCodeFull) {
          last_ = (last_ + static_cast<std::uint32_t>(multi - kMultiCodeFull)) & 3;
          continue;
        }
      }
      break;
    }
    std::memcpy(out, &last_time_[last_], 8);
  }

 private:
  // A difference near multi * the last difference; extreme multiples become the new reference after 4 in a row.
  std::int32_t MultipleDiff(LazDecoder& dec, int multi) {
    const std::uint32_t last_diff = static_cast<std::uint32_t>(last_diff_[last_]);
    auto times = [&](int f) { return static_cast<std::int32_t>(static_cast<std::uint32_t>(f) * last_diff); };
    std::int32_t diff;
    bool extreme = false;
    if (multi == 0) {
      diff = ic_.Decode(dec, 0, 7);
      extreme = true;
    } else if (multi < kMulti) {
      diff = ic_.Decode(dec, times(multi), multi < 10 ? 2 : 3);
    } else if (multi == kMulti) {
      diff = ic_.Decode(dec, times(kMulti), 4);
      extreme = true;
    } else {
      const int negative = kMulti - multi;
      if (negative > kMultiMinus) {
        diff = ic_.Decode(dec, times(negative), 5);
      } else {
        diff = ic_.Decode(dec, times(kMultiMinus), 6);
        extreme = true;
      }
    }
    if (extreme && ++extreme_[last_] > 3) {
      last_diff_[last_] = diff;
      extreme_[last_] = 0;
    }
    return diff;
  }

  // A jump too large for 32 bits: a new sequence with the high word predicted and the low word raw.
  void ReadFull(LazDecoder& dec) {
    next_ = (next_ + 1) & 3;
    const auto high = static_cast<std::uint32_t>(
        ic_.Decode(dec, static_cast<std::int32_t>(static_cast<std::uint64_t>(last_time_[last_]) >> 32), 8));
    last_time_[next_] = static_cast<std::int64_t>((static_cast<std::uint64_t>(high) << 32) | dec.ReadInt());
    last_ = next_;
    last_diff_[last_] = 0;
    extreme_[last_] = 0;
  }

  std::uint32_t last_ = 0, next_ = 0;
  std::int64_t last_time_[4] = {};  ///< the double's bits as an integer: LAZ codes differences of those
  std::int32_t last_diff_[4] = {};
  std::int32_t extreme_[4] = {};
  LazSymbolModel m_multi_{kMultiTotal}, m_0diff_{6};
  LazIntegerDecoder ic_{32, 9};
};

// RGB12 v2: which of the six colour bytes changed, then each byte against the previous colour, green and blue
// predicted from red's change.
class Rgb12 {
 public:
  explicit Rgb12(const unsigned char* first) { Reset(first); }
  void Reset(const unsigned char* first) {
    std::memcpy(last_, first, 6);
    m_byte_used_.Reset();
    for (auto& m : m_diff_) m.Reset();
  }

  void Read(LazDecoder& dec, unsigned char* out) {
    const std::uint32_t sym = dec.DecodeSymbol(m_byte_used_);
    std::uint16_t item[3];
    auto lo = [](std::uint16_t v) { return static_cast<int>(v & 0xFF); };
    auto hi = [](std::uint16_t v) { return static_cast<int>(v >> 8); };
    item[0] = (sym & 1) ? U8Fold(static_cast<int>(dec.DecodeSymbol(m_diff_[0])) + lo(last_[0])) : lo(last_[0]);
    item[0] |=
        (sym & 2) ? U8Fold(static_cast<int>(dec.DecodeSymbol(m_diff_[1])) + hi(last_[0])) << 8 : last_[0] & 0xFF00;
    if (sym & 64) {
      int diff = lo(item[0]) - lo(last_[0]);
      item[1] = (sym & 4) ? U8Fold(static_cast<int>(dec.DecodeSymbol(m_diff_[2])) + U8Clamp(diff + lo(last_[1])))
                          : lo(last_[1]);
      if (sym & 16) {
        diff = (diff + (lo(item[1]) - lo(last_[1]))) / 2;
        item[2] = U8Fold(static_cast<int>(dec.DecodeSymbol(m_diff_[4])) + U8Clamp(diff + lo(last_[2])));
      } else {
        item[2] = lo(last_[2]);
      }
      diff = hi(item[0]) - hi(last_[0]);
      item[1] |= (sym & 8) ? U8Fold(static_cast<int>(dec.DecodeSymbol(m_diff_[3])) + U8Clamp(diff + hi(last_[1]))) << 8
                           : last_[1] & 0xFF00;
      if (sym & 32) {
        diff = (diff + (hi(item[1]) - hi(last_[1]))) / 2;
        item[2] |= U8Fold(static_cast<int>(dec.DecodeSymbol(m_diff_[5])) + U8Clamp(diff + hi(last_[2]))) << 8;
      } else {
        item[2] |= last_[2] & 0xFF00;
      }
    } else {
      item[1] = item[2] = item[0];  // grey: one channel coded for all three
    }
    std::memcpy(last_, item, 6);
    std::memcpy(out, item, 6);
  }

 private:
  std::uint16_t last_[3];
  LazSymbolModel m_byte_used_{128};
  LazSymbolModel m_diff_[6] = {LazSymbolModel(256), LazSymbolModel(256), LazSymbolModel(256),
                               LazSymbolModel(256), LazSymbolModel(256), LazSymbolModel(256)};
};

// BYTE v2 (extra bytes): each byte as a difference to the previous point's, one model per byte.
class Bytes {
 public:
  Bytes(const unsigned char* first, size_t n) : last_(first, first + n), m_(n, LazSymbolModel(256)) {}

  void Read(LazDecoder& dec, unsigned char* out) {
    for (size_t i = 0; i < last_.size(); ++i)
      out[i] = last_[i] = U8Fold(static_cast<int>(last_[i]) + static_cast<int>(dec.DecodeSymbol(m_[i])));
  }

 private:
  std::vector<unsigned char> last_;
  std::vector<LazSymbolModel> m_;
};

// The points after the first, items in LASzip's record order POINT10 [GPSTIME11] [RGB12] [BYTE]. Not inlined
// into its caller: the item decoders are thread_locals there, whose addresses GCC would recompute (a call into
// the dynamic linker from a shared library) at every use instead of keeping them in registers.
template <bool kGps, bool kRgb>
__attribute__((noinline)) void DecodeLoop(LazDecoder& dec, size_t count, size_t record, Point10& point,
                                          GpsTime11* gps, Rgb12* rgb, Bytes* bytes, unsigned char* out) {
  constexpr size_t kRgbAt = kGps ? 28 : 20, kBytesAt = 20 + (kGps ? 8 : 0) + (kRgb ? 6 : 0);
  for (size_t p = 1; p < count; ++p) {
    unsigned char* r = out + p * record;
    point.Read(dec, r);
    if constexpr (kGps) gps->Read(dec, r + 20);
    if constexpr (kRgb) rgb->Read(dec, r + kRgbAt);
    if (bytes) bytes->Read(dec, r + kBytesAt);
  }
}

template <typename Item>
Item& ResetItem(std::optional<Item>& item, const unsigned char* first) {
  if (item)
    item->Reset(first);
  else
    item.emplace(first);
  return *item;
}

template <bool kGps, bool kRgb>
void DecodeRest(LazDecoder& dec, size_t count, size_t record, size_t extra, unsigned char* out) {
  constexpr size_t kRgbAt = kGps ? 28 : 20, kBytesAt = 20 + (kGps ? 8 : 0) + (kRgb ? 6 : 0);
  // One set of item decoders per thread, reset per chunk: building their ~100 models' buffers anew each chunk
  // (allocation, first touch) cost more than decoding a small chunk's models.
  thread_local std::optional<Point10> point;
  thread_local std::optional<GpsTime11> gps;
  thread_local std::optional<Rgb12> rgb;
  std::optional<Bytes> bytes;
  if (extra > 0) bytes.emplace(out + kBytesAt, extra);
  DecodeLoop<kGps, kRgb>(dec, count, record, ResetItem(point, out), kGps ? &ResetItem(gps, out + 20) : nullptr,
                         kRgb ? &ResetItem(rgb, out + kRgbAt) : nullptr, bytes ? &*bytes : nullptr, out);
}

}  // namespace

void DecodePointwiseChunk(const LazVlr& vlr, LazBytes bytes, size_t count, unsigned char* out) {
  if (count == 0) return;
  size_t record = 0;
  for (const LazItem& item : vlr.items) record += item.size;
  // The first record is stored raw.
  for (size_t i = 0; i < record; ++i) out[i] = bytes.Next();
  if (count == 1) return;

  // Which items, checked to be in the order every LAZ writer uses (LASzip's), so their offsets are fixed.
  bool gps = false, rgb = false;
  size_t extra = 0, at = 0;
  for (const LazItem& item : vlr.items) {
    const auto type = static_cast<LazItemType>(item.type);
    const bool in_order = type == LazItemType::kPoint10   ? at == 0
                          : type == LazItemType::kGpsTime11 ? at == 20 && !gps && !rgb && extra == 0
                          : type == LazItemType::kRgb12     ? !rgb && extra == 0
                          : type == LazItemType::kByte      ? extra == 0
                                                            : false;
    if (!in_order) throw LazCorrupt{"item " + LazItemName(item) + " at byte " + std::to_string(at) +
                                    " of a pointwise record (expected POINT10, GPSTIME11, RGB12, BYTE in that order)"};
    gps |= type == LazItemType::kGpsTime11;
    rgb |= type == LazItemType::kRgb12;
    if (type == LazItemType::kByte) extra = item.size;
    at += item.size;
  }
  LazDecoder dec;
  dec.Init(bytes);
  if (gps && rgb)
    DecodeRest<true, true>(dec, count, record, extra, out);
  else if (gps)
    DecodeRest<true, false>(dec, count, record, extra, out);
  else if (rgb)
    DecodeRest<false, true>(dec, count, record, extra, out);
  else
    DecodeRest<false, false>(dec, count, record, extra, out);
}

}  // namespace voxfuse::io::detail
