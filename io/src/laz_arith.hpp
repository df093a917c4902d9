// Internal: the entropy decoder of LAZ (LAZ specification 1.4: an adaptive range coder after Amir Said's
// FastAC, 32-bit state, bytes read big-endian), its adaptive bit and symbol models, and the integer decompressor
// that codes a correction to a prediction as (bit count k, k low bits).
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace voxfuse::io::detail {

/// Thrown by the decoder when it needs bytes past the end of its buffer; the chunk reader turns it into a
/// voxfuse::Error naming the file and the chunk. (A LAZ encoder pads its stream, so a valid chunk never overruns.)
struct LazOverrun {};

/// Bytes of one arithmetic-coded stream (a pointwise chunk or one layer of a layered chunk).
struct LazBytes {
  const unsigned char* p = nullptr;
  const unsigned char* end = nullptr;
  unsigned char Next() {
    if (p == end) throw LazOverrun{};
    return *p++;
  }
};

/// Adaptive binary model: probability of 0 in 13 bits, re-estimated on a growing cycle (at most every 64 bits).
struct LazBitModel {
  std::uint32_t bit_0_count = 1, bit_count = 2, bit_0_prob = 1u << 12, bits_until_update = 4, update_cycle = 4;
  void Update();
};

/// Adaptive model over `symbols` values: cumulative distribution in 15 bits, plus for more than 16 symbols a
/// lookup table that narrows the binary search during decoding.
/// The three arrays live in one flat buffer, and a fresh model is a copy of a per-thread prototype of its size:
/// chunks start ~150 fresh models each, and building their initial distribution dominated small chunks.
class LazSymbolModel {
 public:
  explicit LazSymbolModel(std::uint32_t symbols = 2);
  LazSymbolModel(const LazSymbolModel& o) { *this = o; }
  LazSymbolModel& operator=(const LazSymbolModel& o);
  LazSymbolModel(LazSymbolModel&&) noexcept = default;  // the buffer moves, so the array pointers stay valid
  LazSymbolModel& operator=(LazSymbolModel&&) noexcept = default;
  void Update();
  /// Back to the fresh state of a model of `symbols` symbols, reusing the buffer (no allocation).
  void Reset() { *this = Prototype(symbols); }
  /// The fresh model of `symbols` symbols (a per-thread cache).
  static const LazSymbolModel& Prototype(std::uint32_t symbols);
  /// A placeholder without storage, to be assigned a Prototype() before use.
  struct Unset {};
  explicit LazSymbolModel(Unset) {}
  /// Decoder-table entries Update writes per symbol without a loop.
  static constexpr std::uint32_t kTableRun = 4;

  std::uint32_t symbols = 0, last_symbol = 0;
  std::uint32_t table_size = 0, table_shift = 0;
  std::uint32_t total_count = 0, update_cycle = 0, symbols_until_update = 0;
  std::uint32_t* distribution = nullptr;   ///< [symbols]
  std::uint32_t* symbol_count = nullptr;   ///< [symbols]
  std::uint32_t* decoder_table = nullptr;  ///< [table_size + 2 (+ kTableRun spare)], null without a table

 private:
  struct Build {};
  LazSymbolModel(std::uint32_t symbols, Build);
  void Point();
  std::vector<std::uint32_t> store_;
};

class LazDecoder {
 public:
  static constexpr std::uint32_t kMinLength = 0x01000000u;

  /// Starts decoding `bytes` (reads the first four).
  void Init(LazBytes bytes) {
    in_ = bytes;
    length_ = 0xFFFFFFFFu;
    value_ = 0;
    for (int i = 0; i < 4; ++i) value_ = (value_ << 8) | in_.Next();
  }

  std::uint32_t DecodeBit(LazBitModel& m) {
    const std::uint32_t x = m.bit_0_prob * (length_ >> 13);
    std::uint32_t sym;
    if (value_ < x) {
      length_ = x;
      ++m.bit_0_count;
      sym = 0;
    } else {
      value_ -= x;
      length_ -= x;
      sym = 1;
    }
    if (length_ < kMinLength) Renormalise();
    if (--m.bits_until_update == 0) m.Update();
    return sym;
  }

  std::uint32_t DecodeSymbol(LazSymbolModel& m);

  /// `bits` (1-32) raw bits, coded with a uniform distribution.
  std::uint32_t ReadBits(std::uint32_t bits) {
    if (bits > 19) {
      const std::uint32_t low = ReadShort();
      return (ReadBits(bits - 16) << 16) | low;
    }
    const std::uint32_t sym = value_ / (length_ >>= bits);
    value_ -= length_ * sym;
    if (length_ < kMinLength) Renormalise();
    return sym;
  }
  std::uint32_t ReadShort() {
    const std::uint32_t sym = value_ / (length_ >>= 16);
    value_ -= length_ * sym;
    if (length_ < kMinLength) Renormalise();
    return sym;
  }
  std::uint32_t ReadInt() {
    const std::uint32_t low = ReadShort();
    return (ReadShort() << 16) | low;
  }

 private:
  void Renormalise() {
    if (in_.end - in_.p >= 4) {  // at most 3 bytes per call (length_ >= 1 after a decode): no bound checks
      do {
        value_ = (value_ << 8) | *in_.p++;
      } while ((length_ <<= 8) < kMinLength);
      return;
    }
    do {
      value_ = (value_ << 8) | in_.Next();
    } while ((length_ <<= 8) < kMinLength);
  }

  LazBytes in_;
  std::uint32_t value_ = 0, length_ = 0xFFFFFFFFu;  // a decoder never Init()ed overruns, never divides by 0
};

/// Decodes integers of `bits` bits as prediction + correction; the correction's magnitude class k (its bit
/// count) is coded with one symbol model per context, its value with one model per k (the low bits beyond
/// `bits_high` raw). Results wrap modulo 2^bits, as the encoder's do.
class LazIntegerDecoder {
 public:
  explicit LazIntegerDecoder(std::uint32_t bits = 16, std::uint32_t contexts = 1, std::uint32_t bits_high = 8);
  /// Fresh models (the start of a chunk).
  void Reset();
  std::int32_t Decode(LazDecoder& dec, std::int32_t prediction, std::uint32_t context = 0);
  /// The magnitude class k of the last correction: LAZ uses it as a context for the next coordinate.
  std::uint32_t k() const { return k_; }

 private:
  std::int32_t ReadCorrector(LazDecoder& dec, LazSymbolModel& bits_model);

  std::uint32_t bits_, contexts_, bits_high_;
  std::uint32_t corr_bits_ = 0, corr_range_ = 0;
  std::int32_t corr_min_ = 0;
  std::uint32_t k_ = 0;
  // Models are created on first use: a model's state depends only on its own history, so this equals LAZ's
  // creating them all up front, and spares building ~50 unused models per chunk.
  // Reset() only marks them stale, so a decoder reused for the next chunk keeps its buffers.
  LazSymbolModel& BitsModel(std::uint32_t context) {
    if (!bits_live_[context]) {
      m_bits_[context] = LazSymbolModel::Prototype(corr_bits_ + 1);
      bits_live_[context] = 1;
    }
    return m_bits_[context];
  }
  LazSymbolModel& CorrectorModel(std::uint32_t k) {
    if (!corrector_live_[k - 1]) {
      m_corrector_[k - 1] = LazSymbolModel::Prototype(1u << (k <= bits_high_ ? k : bits_high_));
      corrector_live_[k - 1] = 1;
    }
    return m_corrector_[k - 1];
  }
  std::vector<LazSymbolModel> m_bits_;
  std::vector<unsigned char> bits_live_;
  LazBitModel m_corrector0_;
  std::vector<LazSymbolModel> m_corrector_;  ///< index k-1 for k = 1..corr_bits
  std::vector<unsigned char> corrector_live_;
};

/// Per-context symbol models created on first use, as LAZ creates them (a fresh model's state is part of the
/// format, so this only saves building models for contexts a chunk never visits).
/// Reset() marks them all stale and keeps their buffers, for a decoder reused across chunks.
class LazLazyModels {
 public:
  LazLazyModels(size_t contexts, std::uint32_t symbols)
      : models_(contexts, LazSymbolModel(LazSymbolModel::Unset{})), live_(contexts, 0), symbols_(symbols) {}
  LazSymbolModel& operator[](size_t i) {
    if (!live_[i]) {
      models_[i] = LazSymbolModel::Prototype(symbols_);
      live_[i] = 1;
    }
    return models_[i];
  }
  void Reset() { std::fill(live_.begin(), live_.end(), static_cast<unsigned char>(0)); }

 private:
  std::vector<LazSymbolModel> models_;
  std::vector<unsigned char> live_;
  std::uint32_t symbols_;
};

/// Running median of the last five values (approximate, as LAZ defines it: insertion alternates ends).
class LazMedian5 {
 public:
  void Add(std::int32_t v);
  std::int32_t Get() const { return v_[2]; }

 private:
  std::int32_t v_[5] = {0, 0, 0, 0, 0};
  bool high_ = true;
};

// The hot paths, inline so the item decoders' calls compile to straight-line code.
inline std::uint32_t LazDecoder::DecodeSymbol(LazSymbolModel& m) {
  std::uint32_t sym, x, y = length_;
  const std::uint32_t* dist = m.distribution;
  if (m.table_size != 0) {
    // The table brackets the symbol; a short binary search finishes.
    const std::uint32_t dv = value_ / (length_ >>= 15);
    // A valid stream keeps value_ < length_, so dv < 2^15 and t <= table_size; a corrupt one may not.
    const std::uint32_t t = std::min(dv >> m.table_shift, m.table_size);
    sym = m.decoder_table[t];
    std::uint32_t n = m.decoder_table[t + 1] + 1;
    // Branch-free bisection: the comparisons are data-dependent coin flips a predictor cannot learn.
    while (n > sym + 1) {
      const std::uint32_t k = (sym + n) >> 1;
      const std::uint32_t above = 0u - static_cast<std::uint32_t>(dist[k] > dv);
      n = (k & above) | (n & ~above);
      sym = (sym & above) | (k & ~above);
    }
    x = dist[sym] * length_;
    if (sym != m.last_symbol) y = dist[sym + 1] * length_;
  } else {
    x = sym = 0;
    length_ >>= 15;
    std::uint32_t n = m.symbols, k = n >> 1;
    do {
      const std::uint32_t z = length_ * dist[k];
      const std::uint32_t above = 0u - static_cast<std::uint32_t>(z > value_);
      n = (k & above) | (n & ~above);
      y = (z & above) | (y & ~above);
      sym = (sym & above) | (k & ~above);
      x = (x & above) | (z & ~above);
    } while ((k = (sym + n) >> 1) != sym);
  }
  value_ -= x;
  length_ = y - x;
  if (length_ < kMinLength) Renormalise();
  ++m.symbol_count[sym];
  if (--m.symbols_until_update == 0) m.Update();
  return sym;
}

inline std::int32_t LazIntegerDecoder::ReadCorrector(LazDecoder& dec, LazSymbolModel& bits_model) {
  k_ = dec.DecodeSymbol(bits_model);
  if (k_ == 0) return static_cast<std::int32_t>(dec.DecodeBit(m_corrector0_));
  if (k_ >= 32) return corr_min_;
  std::uint32_t c;
  if (k_ <= bits_high_) {
    c = dec.DecodeSymbol(CorrectorModel(k_));
  } else {
    // The high bits are modelled, the low k - bits_high bits are near uniform and sent raw.
    const std::uint32_t low_bits = k_ - bits_high_;
    c = dec.DecodeSymbol(CorrectorModel(k_));
    c = (c << low_bits) | dec.ReadBits(low_bits);
  }
  // Class k holds the corrections in [-(2^k - 1), -2^(k-1)] and [2^(k-1) + 1, 2^k].
  const std::int64_t value =
      c >= (1u << (k_ - 1)) ? static_cast<std::int64_t>(c) + 1 : static_cast<std::int64_t>(c) - ((1ll << k_) - 1);
  return static_cast<std::int32_t>(value);
}

inline std::int32_t LazIntegerDecoder::Decode(LazDecoder& dec, std::int32_t prediction, std::uint32_t context) {
  // Unsigned sum: the encoder's arithmetic wraps modulo 2^32.
  auto real = static_cast<std::int32_t>(static_cast<std::uint32_t>(prediction) +
                                        static_cast<std::uint32_t>(ReadCorrector(dec, BitsModel(context))));
  if (corr_range_ != 0) {
    if (real < 0)
      real += static_cast<std::int32_t>(corr_range_);
    else if (real >= static_cast<std::int32_t>(corr_range_))
      real -= static_cast<std::int32_t>(corr_range_);
  }
  return real;
}

/// Adds a GPS time difference to the time's bits modulo 2^64, as the encoder's integer arithmetic does.
inline void AddWrapping(std::int64_t& time_bits, std::int32_t diff) {
  time_bits = static_cast<std::int64_t>(static_cast<std::uint64_t>(time_bits) +
                                        static_cast<std::uint64_t>(static_cast<std::int64_t>(diff)));
}

/// Wraps a byte sum into 0..255 (the LAZ "fold").
inline std::uint8_t U8Fold(int n) { return static_cast<std::uint8_t>(n < 0 ? n + 256 : n > 255 ? n - 256 : n); }
inline int U8Clamp(int n) { return n <= 0 ? 0 : n >= 255 ? 255 : n; }

}  // namespace voxfuse::io::detail
