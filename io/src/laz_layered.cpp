// Layered-chunked LAZ: the chunk layout, and the items that extend POINT14 (RGB14 / RGBNIR14 / BYTE14 v3).
#include "laz_layered.hpp"

#include <array>
#include <cstring>
#include <optional>
#include <vector>

namespace voxfuse::io::detail {
namespace {

// Each extension item keeps one state per scanner channel, like POINT14. LASzip's v3 readers (and so the files
// its v3 writers produce) switch the models to the new channel's, but when that channel was seen before, the
// first point after the switch still predicts from, and updates, the previous channel's last values. Decoding
// must follow the encoder, so SwitchContext reproduces that.
template <typename State>
class PerChannel {
 public:
  void Reset(std::uint32_t context, const typename State::Item& seed) {
    for (auto& s : states_) s.reset();
    current_ = context;
    states_[current_].emplace(seed);
  }
  /// The state whose models to use and the item values to predict from, for a point of channel `context`.
  std::pair<State*, typename State::Item*> SwitchContext(std::uint32_t context) {
    typename State::Item* last = &states_[current_]->last;
    if (context != current_) {
      current_ = context;
      if (!states_[current_]) {
        states_[current_].emplace(*last);
        last = &states_[current_]->last;
      }
    }
    return {&*states_[current_], last};
  }

 private:
  std::array<std::optional<State>, 4> states_;
  std::uint32_t current_ = 0;
};

struct RgbState {
  using Item = std::array<std::uint16_t, 4>;  // R G B NIR
  explicit RgbState(const Item& seed) : last(seed) {}
  Item last;
  LazSymbolModel m_rgb_used{128};
  std::vector<LazSymbolModel> m_rgb = std::vector<LazSymbolModel>(6, LazSymbolModel(256));
  LazSymbolModel m_nir_used{4};
  std::vector<LazSymbolModel> m_nir = std::vector<LazSymbolModel>(2, LazSymbolModel(256));
};

// RGB14 v3 (and RGBNIR14 v3: RGB then a NIR layer): the RGB12 v2 scheme, one layer per colour group.
class Rgb14 final : public LazLayeredItem {
 public:
  explicit Rgb14(bool nir) : nir_(nir) {}

  void ReadSizes(LazChunkCursor& cursor) override {
    rgb_size_ = cursor.ReadU32();
    if (nir_) nir_size_ = cursor.ReadU32();
  }
  void Start(LazChunkCursor& cursor, const unsigned char* first, std::uint32_t context) override {
    const LazBytes rgb = cursor.Take(rgb_size_);
    if ((rgb_changed_ = rgb_size_ != 0)) rgb_dec_.Init(rgb);
    if (nir_) {
      const LazBytes nir = cursor.Take(nir_size_);
      if ((nir_changed_ = nir_size_ != 0)) nir_dec_.Init(nir);
    }
    RgbState::Item seed{};
    std::memcpy(seed.data(), first, nir_ ? 8 : 6);
    states_.Reset(context, seed);
  }

  void Read(unsigned char* out, std::uint32_t& context) override {
    auto [s, last] = states_.SwitchContext(context);
    std::uint16_t item[4];
    if (rgb_changed_) {
      DecodeRgb(*s, *last, item);
      std::memcpy(last->data(), item, 6);
    } else {
      std::memcpy(item, last->data(), 6);
    }
    if (nir_) {
      if (nir_changed_) {
        const std::uint16_t prev = (*last)[3];
        const std::uint32_t sym = nir_dec_.DecodeSymbol(s->m_nir_used);
        item[3] =
            (sym & 1) ? U8Fold(static_cast<int>(nir_dec_.DecodeSymbol(s->m_nir[0])) + (prev & 0xFF)) : prev & 0xFF;
        item[3] |=
            (sym & 2) ? U8Fold(static_cast<int>(nir_dec_.DecodeSymbol(s->m_nir[1])) + (prev >> 8)) << 8 : prev & 0xFF00;
        (*last)[3] = item[3];
      } else {
        item[3] = (*last)[3];
      }
    }
    std::memcpy(out, item, nir_ ? 8 : 6);
  }

 private:
  void DecodeRgb(RgbState& s, const RgbState::Item& last, std::uint16_t* item) {
    LazDecoder& dec = rgb_dec_;
    auto lo = [](std::uint16_t v) { return static_cast<int>(v & 0xFF); };
    auto hi = [](std::uint16_t v) { return static_cast<int>(v >> 8); };
    auto sym_of = [&](int i) { return static_cast<int>(dec.DecodeSymbol(s.m_rgb[i])); };
    const std::uint32_t sym = dec.DecodeSymbol(s.m_rgb_used);
    item[0] = (sym & 1) ? U8Fold(sym_of(0) + lo(last[0])) : lo(last[0]);
    item[0] |= (sym & 2) ? U8Fold(sym_of(1) + hi(last[0])) << 8 : last[0] & 0xFF00;
    if (sym & 64) {
      int diff = lo(item[0]) - lo(last[0]);
      item[1] = (sym & 4) ? U8Fold(sym_of(2) + U8Clamp(diff + lo(last[1]))) : lo(last[1]);
      if (sym & 16) {
        diff = (diff + (lo(item[1]) - lo(last[1]))) / 2;
        item[2] = U8Fold(sym_of(4) + U8Clamp(diff + lo(last[2])));
      } else {
        item[2] = lo(last[2]);
      }
      diff = hi(item[0]) - hi(last[0]);
      item[1] |= (sym & 8) ? U8Fold(sym_of(3) + U8Clamp(diff + hi(last[1]))) << 8 : last[1] & 0xFF00;
      if (sym & 32) {
        diff = (diff + (hi(item[1]) - hi(last[1]))) / 2;
        item[2] |= U8Fold(sym_of(5) + U8Clamp(diff + hi(last[2]))) << 8;
      } else {
        item[2] |= last[2] & 0xFF00;
      }
    } else {
      item[1] = item[2] = item[0];  // grey
    }
  }

  bool nir_;
  std::uint32_t rgb_size_ = 0, nir_size_ = 0;
  bool rgb_changed_ = false, nir_changed_ = false;
  LazDecoder rgb_dec_, nir_dec_;
  PerChannel<RgbState> states_;
};

struct ByteState {
  using Item = std::vector<unsigned char>;
  explicit ByteState(const Item& seed) : last(seed), m(seed.size(), LazSymbolModel(256)) {}
  Item last;
  std::vector<LazSymbolModel> m;
};

// BYTE14 v3 (extra bytes): one layer per byte, each a difference to the channel's previous value.
class Byte14 final : public LazLayeredItem {
 public:
  explicit Byte14(size_t count) : sizes_(count), changed_(count), dec_(count) {}

  void ReadSizes(LazChunkCursor& cursor) override {
    for (auto& size : sizes_) size = cursor.ReadU32();
  }
  void Start(LazChunkCursor& cursor, const unsigned char* first, std::uint32_t context) override {
    for (size_t i = 0; i < sizes_.size(); ++i) {
      const LazBytes bytes = cursor.Take(sizes_[i]);
      if ((changed_[i] = sizes_[i] != 0)) dec_[i].Init(bytes);
    }
    states_.Reset(context, ByteState::Item(first, first + sizes_.size()));
  }
  void Read(unsigned char* out, std::uint32_t& context) override {
    auto [s, last] = states_.SwitchContext(context);
    for (size_t i = 0; i < sizes_.size(); ++i) {
      if (changed_[i])
        (*last)[i] = U8Fold(static_cast<int>((*last)[i]) + static_cast<int>(dec_[i].DecodeSymbol(s->m[i])));
      out[i] = (*last)[i];
    }
  }

 private:
  std::vector<std::uint32_t> sizes_;
  std::vector<char> changed_;
  std::vector<LazDecoder> dec_;
  PerChannel<ByteState> states_;
};

}  // namespace

std::unique_ptr<LazLayeredItem> MakeLazRgb14(bool nir) { return std::make_unique<Rgb14>(nir); }
std::unique_ptr<LazLayeredItem> MakeLazByte14(size_t count) { return std::make_unique<Byte14>(count); }

void DecodeLayeredChunk(const LazVlr& vlr, LazBytes bytes, size_t count, unsigned char* out) {
  if (count == 0) return;
  size_t record = 0;
  for (const LazItem& item : vlr.items) record += item.size;
  for (size_t i = 0; i < record; ++i) out[i] = bytes.Next();  // the first record, raw
  if (count == 1) return;

  std::vector<std::unique_ptr<LazLayeredItem>> items;
  std::vector<size_t> offsets;
  size_t at = 0;
  for (const LazItem& item : vlr.items) {
    switch (static_cast<LazItemType>(item.type)) {
      case LazItemType::kPoint14:
        items.push_back(MakeLazPoint14());
        break;
      case LazItemType::kRgb14:
        items.push_back(MakeLazRgb14(false));
        break;
      case LazItemType::kRgbNir14:
        items.push_back(MakeLazRgb14(true));
        break;
      case LazItemType::kByte14:
        items.push_back(MakeLazByte14(item.size));
        break;
      default:
        throw LazCorrupt{"item " + LazItemName(item) + " in a layered chunk"};
    }
    offsets.push_back(at);
    at += item.size;
  }
  LazChunkCursor cursor{bytes};
  // The stored count is informative (it lets a streaming reader size variable chunks); the chunk table's
  // count is authoritative, and a disagreement means a damaged chunk.
  const std::uint32_t stored = cursor.ReadU32();
  if (stored != count && stored != count - 1)
    throw LazCorrupt{"chunk says " + std::to_string(stored) + " points, the chunk table " + std::to_string(count)};
  for (auto& item : items) item->ReadSizes(cursor);
  std::uint32_t context = (out[15] >> 4) & 3u;  // scanner channel of the first point
  for (size_t i = 0; i < items.size(); ++i) items[i]->Start(cursor, out + offsets[i], context);
  for (size_t p = 1; p < count; ++p) {
    unsigned char* r = out + p * record;
    for (size_t i = 0; i < items.size(); ++i) items[i]->Read(r + offsets[i], context);
  }
}

}  // namespace voxfuse::io::detail
