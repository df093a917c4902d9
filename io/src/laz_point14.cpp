// POINT14 v3: the 30-byte core of point formats 6-10, in nine layers (returns+XY, Z, classification, flags,
// intensity, scan angle, user data, point source, GPS time). Predictions are kept per scanner channel (up to four
// contexts), each against the previous point of the same channel.
#include "laz_layered.hpp"

#include <cstring>
#include <optional>

namespace voxfuse::io::detail {
namespace {

// Context tables of the LAZ specification 1.4, indexed [number of returns][return number] (4-bit fields).
constexpr std::uint8_t kReturnMap6[16][16] = {
    {0, 1, 2, 3, 4, 5, 3, 4, 4, 5, 5, 5, 5, 5, 5, 5}, {1, 0, 1, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3},
    {2, 1, 2, 4, 4, 4, 4, 4, 4, 4, 4, 3, 3, 3, 3, 3}, {3, 3, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4}, {5, 3, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {3, 3, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4}, {4, 3, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4}, {5, 3, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4},
    {5, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 4, 4, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4, 4}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5}};
// Return level: |n - r| capped at 7.
std::uint32_t ReturnLevel8(std::uint32_t n, std::uint32_t r) {
  const std::uint32_t d = n > r ? n - r : r - n;
  return d < 7 ? d : 7;
}

constexpr int kMulti = 500, kMultiMinus = -10;
constexpr int kMultiCodeFull = kMulti - kMultiMinus + 1;  // 511
constexpr int kMultiTotal = kMulti - kMultiMinus + 5;     // 515

// The fields of a format-6 core record, unpacked.
struct Point14 {
  std::int32_t x = 0, y = 0, z = 0;
  std::uint16_t intensity = 0;
  std::uint32_t return_number = 0, number_of_returns = 0;
  std::uint32_t class_flags = 0, scanner_channel = 0, scan_direction = 0, edge = 0;
  std::uint8_t classification = 0, user_data = 0;
  std::int16_t scan_angle = 0;
  std::uint16_t source = 0;
  std::int64_t gps = 0;  ///< the double's bits
  bool gps_changed = false;

  static Point14 From(const unsigned char* r) {
    Point14 p;
    std::memcpy(&p.x, r, 4);
    std::memcpy(&p.y, r + 4, 4);
    std::memcpy(&p.z, r + 8, 4);
    std::memcpy(&p.intensity, r + 12, 2);
    p.return_number = r[14] & 15u;
    p.number_of_returns = r[14] >> 4;
    p.class_flags = r[15] & 15u;
    p.scanner_channel = (r[15] >> 4) & 3u;
    p.scan_direction = (r[15] >> 6) & 1u;
    p.edge = r[15] >> 7;
    p.classification = r[16];
    p.user_data = r[17];
    std::memcpy(&p.scan_angle, r + 18, 2);
    std::memcpy(&p.source, r + 20, 2);
    std::memcpy(&p.gps, r + 22, 8);
    return p;
  }
  void To(unsigned char* r) const {
    std::memcpy(r, &x, 4);
    std::memcpy(r + 4, &y, 4);
    std::memcpy(r + 8, &z, 4);
    std::memcpy(r + 12, &intensity, 2);
    r[14] = static_cast<unsigned char>(return_number | (number_of_returns << 4));
    r[15] = static_cast<unsigned char>(class_flags | (scanner_channel << 4) | (scan_direction << 6) | (edge << 7));
    r[16] = classification;
    r[17] = user_data;
    std::memcpy(r + 18, &scan_angle, 2);
    std::memcpy(r + 20, &source, 2);
    std::memcpy(r + 22, &gps, 8);
  }
};

// Models and predictions of one scanner channel, fresh at each chunk start and at a channel's first point.
struct Context {
  explicit Context(const Point14& seed) : last(seed) {
    last.gps_changed = false;
    for (auto& v : last_intensity) v = seed.intensity;
    for (auto& v : last_z) v = seed.z;
    last_gps[0] = seed.gps;
  }
  Point14 last;
  std::uint16_t last_intensity[8];
  std::int32_t last_z[8];
  LazMedian5 median_x[12], median_y[12];
  LazSymbolModel m_changed[8] = {LazSymbolModel(128), LazSymbolModel(128), LazSymbolModel(128), LazSymbolModel(128),
                                 LazSymbolModel(128), LazSymbolModel(128), LazSymbolModel(128), LazSymbolModel(128)};
  LazSymbolModel m_scanner_channel{3}, m_return_number_gps_same{13};
  LazLazyModels m_number_of_returns{16, 16}, m_return_number{16, 16};
  LazIntegerDecoder ic_dx{32, 2}, ic_dy{32, 22}, ic_z{32, 20};
  LazLazyModels m_classification{64, 256}, m_flags{64, 64}, m_user_data{64, 256};
  LazIntegerDecoder ic_intensity{16, 4}, ic_scan_angle{16, 2}, ic_source{16};
  // GPS time: up to four interleaved sequences, each predicted as a multiple of its last difference.
  std::uint32_t gps_last = 0, gps_next = 0;
  std::int64_t last_gps[4] = {};
  std::int32_t last_gps_diff[4] = {};
  std::int32_t extreme[4] = {};
  LazSymbolModel m_gps_multi{kMultiTotal}, m_gps_0diff{5};
  LazIntegerDecoder ic_gps{32, 9};
};

enum Layer { kXY, kZ, kClass, kFlags, kIntensity, kScanAngle, kUserData, kSource, kGps, kLayers };

class Point14Decoder final : public LazLayeredItem {
 public:
  void ReadSizes(LazChunkCursor& cursor) override {
    for (auto& size : sizes_) size = cursor.ReadU32();
  }

  void Start(LazChunkCursor& cursor, const unsigned char* first, std::uint32_t context) override {
    if (sizes_[kXY] == 0) throw LazCorrupt{"POINT14 chunk without its XY layer"};
    for (int l = 0; l < kLayers; ++l) {
      const LazBytes bytes = cursor.Take(sizes_[l]);
      changed_[l] = sizes_[l] != 0;
      if (changed_[l]) dec_[l].Init(bytes);
    }
    for (auto& c : contexts_) c.reset();
    current_ = context;  // the first point's scanner channel
    contexts_[current_].emplace(Point14::From(first));
  }

  void Read(unsigned char* out, std::uint32_t& context) override {
    Context* c = &*contexts_[current_];
    LazDecoder& xy = dec_[kXY];
    // Context of the previous point's returns (single / first / last / intermediate) and whether its GPS time
    // changed.
    const Point14& prev = c->last;
    std::uint32_t lpr = (prev.return_number == 1 ? 1u : 0u) + (prev.return_number >= prev.number_of_returns ? 2u : 0u) +
                        (prev.gps_changed ? 4u : 0u);
    const std::uint32_t changed = xy.DecodeSymbol(c->m_changed[lpr]);
    if (changed & (1u << 6)) {
      // Another scanner channel: its own context, seeded from this one's last point on its first appearance.
      const std::uint32_t diff = xy.DecodeSymbol(c->m_scanner_channel);
      const std::uint32_t channel = (current_ + diff + 1) % 4;
      if (!contexts_[channel]) contexts_[channel].emplace(c->last);
      current_ = channel;
      c = &*contexts_[current_];
      c->last.scanner_channel = channel;
    }
    context = current_;
    Point14& p = c->last;
    const bool source_changed = changed & (1u << 5);
    const std::uint32_t gps_changed = (changed >> 4) & 1u;
    const bool scan_angle_changed = changed & (1u << 3);

    const std::uint32_t last_n = p.number_of_returns, last_r = p.return_number;
    if (changed & (1u << 2)) p.number_of_returns = xy.DecodeSymbol(c->m_number_of_returns[last_n]);
    const std::uint32_t n = p.number_of_returns;
    switch (changed & 3u) {
      case 0:
        break;
      case 1:
        p.return_number = (last_r + 1) % 16;
        break;
      case 2:
        p.return_number = (last_r + 15) % 16;
        break;
      default:
        if (gps_changed) {
          p.return_number = xy.DecodeSymbol(c->m_return_number[last_r]);
        } else {
          p.return_number = (last_r + xy.DecodeSymbol(c->m_return_number_gps_same) + 2) % 16;
        }
    }
    const std::uint32_t r = p.return_number;
    const std::uint32_t m = kReturnMap6[n][r], l = ReturnLevel8(n, r);
    const std::uint32_t cpr = (r == 1 ? 2u : 0u) + (r >= n ? 1u : 0u);

    // X, Y: differences predicted by the median of this return map's recent ones; the magnitude k of the X
    // correction picks Y's context, their mean picks Z's.
    const std::uint32_t slot = (m << 1) | gps_changed;
    const std::int32_t dx = c->ic_dx.Decode(xy, c->median_x[slot].Get(), n == 1);
    p.x = static_cast<std::int32_t>(static_cast<std::uint32_t>(p.x) + static_cast<std::uint32_t>(dx));
    c->median_x[slot].Add(dx);
    std::uint32_t k_bits = c->ic_dx.k();
    const std::int32_t dy = c->ic_dy.Decode(xy, c->median_y[slot].Get(), (n == 1) + (k_bits < 20 ? k_bits & ~1u : 20));
    p.y = static_cast<std::int32_t>(static_cast<std::uint32_t>(p.y) + static_cast<std::uint32_t>(dy));
    c->median_y[slot].Add(dy);

    if (changed_[kZ]) {
      k_bits = (c->ic_dx.k() + c->ic_dy.k()) / 2;
      p.z = c->ic_z.Decode(dec_[kZ], c->last_z[l], (n == 1) + (k_bits < 18 ? k_bits & ~1u : 18));
      c->last_z[l] = p.z;
    }
    if (changed_[kClass]) {
      const std::uint32_t ccc = ((p.classification & 0x1Fu) << 1) + (cpr == 3 ? 1u : 0u);
      p.classification = static_cast<std::uint8_t>(dec_[kClass].DecodeSymbol(c->m_classification[ccc]));
    }
    if (changed_[kFlags]) {
      const std::uint32_t last_flags = (p.edge << 5) | (p.scan_direction << 4) | p.class_flags;
      const std::uint32_t flags = dec_[kFlags].DecodeSymbol(c->m_flags[last_flags]);
      p.edge = (flags >> 5) & 1u;
      p.scan_direction = (flags >> 4) & 1u;
      p.class_flags = flags & 15u;
    }
    if (changed_[kIntensity]) {
      const std::uint32_t slot_i = (cpr << 1) | gps_changed;
      p.intensity =
          static_cast<std::uint16_t>(c->ic_intensity.Decode(dec_[kIntensity], c->last_intensity[slot_i], cpr));
      c->last_intensity[slot_i] = p.intensity;
    }
    if (changed_[kScanAngle] && scan_angle_changed)
      p.scan_angle = static_cast<std::int16_t>(c->ic_scan_angle.Decode(dec_[kScanAngle], p.scan_angle, gps_changed));
    if (changed_[kUserData])
      p.user_data = static_cast<std::uint8_t>(dec_[kUserData].DecodeSymbol(c->m_user_data[p.user_data / 4]));
    if (changed_[kSource] && source_changed)
      p.source = static_cast<std::uint16_t>(c->ic_source.Decode(dec_[kSource], p.source));
    if (changed_[kGps] && gps_changed) {
      ReadGpsTime(*c);
      p.gps = c->last_gps[c->gps_last];
    }
    p.To(out);
    p.gps_changed = gps_changed != 0;
  }

 private:
  void ReadGpsTime(Context& c) {
    LazDecoder& dec = dec_[kGps];
    for (;;) {
      std::uint32_t& last = c.gps_last;
      if (c.last_gps_diff[last] == 0) {
        const std::uint32_t multi = dec.DecodeSymbol(c.m_gps_0diff);
        if (multi == 0) {  // a difference that fits 32 bits
          c.last_gps_diff[last] = c.ic_gps.Decode(dec, 0, 0);
          AddWrapping(c.last_gps[last], c.last_gps_diff[last]);
          c.extreme[last] = 0;
        } else if (multi == 1) {
          ReadFullGps(c);
        } else {  // switch to another sequence, which codes this point
          last = (last + multi - 1) & 3;
          continue;
        }
      } else {
        const int multi = static_cast<int>(dec.DecodeSymbol(c.m_gps_multi));
        if (multi == 1) {
          AddWrapping(c.last_gps[last], c.ic_gps.Decode(dec, c.last_gps_diff[last], 1));
          c.extreme[last] = 0;
        } else if (multi < kMultiCodeFull) {
          AddWrapping(c.last_gps[last], MultipleDiff(c, multi));
        } else if (multi == kMultiCodeFull) {
          ReadFullGps(c);
        } else {
          last = (last + static_cast<std::uint32_t>(multi - kMultiCodeFull)) & 3;
          continue;
        }
      }
      return;
    }
  }

  // A difference near `multi` times the last one; extreme multiples become the reference after four in a row.
  std::int32_t MultipleDiff(Context& c, int multi) {
    LazDecoder& dec = dec_[kGps];
    const std::uint32_t last = c.gps_last;
    const auto last_diff = static_cast<std::uint32_t>(c.last_gps_diff[last]);
    auto times = [&](int f) { return static_cast<std::int32_t>(static_cast<std::uint32_t>(f) * last_diff); };
    std::int32_t diff;
    bool extreme = false;
    if (multi == 0) {
      diff = c.ic_gps.Decode(dec, 0, 7);
      extreme = true;
    } else if (multi < kMulti) {
      diff = c.ic_gps.Decode(dec, times(multi), multi < 10 ? 2 : 3);
    } else if (multi == kMulti) {
      diff = c.ic_gps.Decode(dec, times(kMulti), 4);
      extreme = true;
    } else {
      const int negative = kMulti - multi;
      if (negative > kMultiMinus) {
        diff = c.ic_gps.Decode(dec, times(negative), 5);
      } else {
        diff = c.ic_gps.Decode(dec, times(kMultiMinus), 6);
        extreme = true;
      }
    }
    if (extreme && ++c.extreme[last] > 3) {
      c.last_gps_diff[last] = diff;
      c.extreme[last] = 0;
    }
    return diff;
  }

  // A jump beyond 32 bits starts a new sequence: high word predicted, low word raw.
  void ReadFullGps(Context& c) {
    LazDecoder& dec = dec_[kGps];
    c.gps_next = (c.gps_next + 1) & 3;
    const auto high = static_cast<std::uint32_t>(
        c.ic_gps.Decode(dec, static_cast<std::int32_t>(static_cast<std::uint64_t>(c.last_gps[c.gps_last]) >> 32), 8));
    c.last_gps[c.gps_next] = static_cast<std::int64_t>((static_cast<std::uint64_t>(high) << 32) | dec.ReadInt());
    c.gps_last = c.gps_next;
    c.last_gps_diff[c.gps_last] = 0;
    c.extreme[c.gps_last] = 0;
  }

  std::uint32_t sizes_[kLayers] = {};
  bool changed_[kLayers] = {};
  LazDecoder dec_[kLayers];
  std::optional<Context> contexts_[4];
  std::uint32_t current_ = 0;
};

}  // namespace

std::unique_ptr<LazLayeredItem> MakeLazPoint14() { return std::make_unique<Point14Decoder>(); }

}  // namespace voxfuse::io::detail
