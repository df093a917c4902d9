#include "laz_arith.hpp"

#include <memory>

namespace voxfuse::io::detail {
namespace {
constexpr std::uint32_t kBitLengthShift = 13, kBitMaxCount = 1u << 13;
constexpr std::uint32_t kSymLengthShift = 15, kSymMaxCount = 1u << 15;
}  // namespace

void LazBitModel::Update() {
  // Halve the counts when they grow too large so the model keeps adapting.
  if ((bit_count += update_cycle) > kBitMaxCount) {
    bit_count = (bit_count + 1) >> 1;
    bit_0_count = (bit_0_count + 1) >> 1;
    if (bit_0_count == bit_count) ++bit_count;
  }
  const std::uint32_t scale = 0x80000000u / bit_count;
  bit_0_prob = (bit_0_count * scale) >> (31 - kBitLengthShift);
  update_cycle = (5 * update_cycle) >> 2;
  if (update_cycle > 64) update_cycle = 64;
  bits_until_update = update_cycle;
}

LazSymbolModel::LazSymbolModel(std::uint32_t n, Build) : symbols(n), last_symbol(n - 1) {
  if (n > 16) {
    // The table only brackets the bisection, so its size is free to choose (LASzip: about n/4 entries); about
    // one entry per symbol leaves most decodes without a bisection step for the price of a longer Update.
    std::uint32_t table_bits = 3;
    while (n > (1u << table_bits)) ++table_bits;
    table_size = 1u << table_bits;
    table_shift = kSymLengthShift - table_bits;
  }
  // kTableRun spare entries: Update's unconditional stores may run past the last one.
  store_.assign(2 * static_cast<size_t>(n) + (table_size != 0 ? table_size + 2 + kTableRun : 0), 0);
  Point();
  for (std::uint32_t k = 0; k < n; ++k) symbol_count[k] = 1;
  total_count = 0;
  update_cycle = n;
  Update();
  symbols_until_update = update_cycle = (n + 6) >> 1;
}

LazSymbolModel::LazSymbolModel(std::uint32_t n) { *this = Prototype(n); }

const LazSymbolModel& LazSymbolModel::Prototype(std::uint32_t n) {
  // Per-thread prototypes by symbol count (LAZ uses a handful of sizes): no locking, built once per thread.
  constexpr std::uint32_t kCached = 1024;
  thread_local std::vector<std::unique_ptr<LazSymbolModel>> prototypes(kCached);
  thread_local std::unique_ptr<LazSymbolModel> large;  // sizes LAZ never uses, built on each request
  if (n >= kCached) {
    large.reset(new LazSymbolModel(n, Build{}));
    return *large;
  }
  auto& proto = prototypes[n];
  if (!proto) proto.reset(new LazSymbolModel(n, Build{}));
  return *proto;
}

LazSymbolModel& LazSymbolModel::operator=(const LazSymbolModel& o) {
  if (this == &o) return *this;
  symbols = o.symbols;
  last_symbol = o.last_symbol;
  table_size = o.table_size;
  table_shift = o.table_shift;
  total_count = o.total_count;
  update_cycle = o.update_cycle;
  symbols_until_update = o.symbols_until_update;
  store_ = o.store_;
  Point();
  return *this;
}

void LazSymbolModel::Point() {
  distribution = store_.data();
  symbol_count = distribution + symbols;
  decoder_table = table_size != 0 ? symbol_count + symbols : nullptr;
}

void LazSymbolModel::Update() {
  // Members in locals: the array stores below could alias them as far as the compiler knows, and it would reload
  // them every iteration.
  const std::uint32_t n = symbols, shift = table_shift;
  std::uint32_t* const count = symbol_count;
  std::uint32_t* const dist = distribution;
  std::uint32_t* const table = decoder_table;
  std::uint32_t total = total_count + update_cycle;
  if (total > kSymMaxCount) {
    total = 0;
    for (std::uint32_t k = 0; k < n; ++k) total += (count[k] = (count[k] + 1) >> 1);
  }
  total_count = total;
  const std::uint32_t scale = 0x80000000u / total;
  std::uint32_t sum = 0;
  if (table_size == 0) {
    for (std::uint32_t k = 0; k < n; ++k) {
      dist[k] = (scale * sum) >> (31 - kSymLengthShift);
      sum += count[k];
    }
  } else {
    // decoder_table[s] = (the first k whose distribution >> table_shift reaches s) - 1. Each symbol stores its
    // index into the next kTableRun entries unconditionally (entries past its own run are overwritten by the
    // symbols that own them, which come later), so only runs longer than kTableRun take the loop.
    std::uint32_t s = 0;
    for (std::uint32_t k = 0; k < n; ++k) {
      const std::uint32_t d = (scale * sum) >> (31 - kSymLengthShift);
      dist[k] = d;
      sum += count[k];
      const std::uint32_t w = d >> shift, v = k - 1;
      for (std::uint32_t i = 1; i <= kTableRun; ++i) table[s + i] = v;
      if (w > s + kTableRun)
        for (std::uint32_t i = s + kTableRun + 1; i <= w; ++i) table[i] = v;
      s = w;  // distribution is non-decreasing
    }
    table[0] = 0;
    const std::uint32_t size = table_size;
    while (s <= size) table[++s] = n - 1;
  }
  update_cycle = (5 * update_cycle) >> 2;
  const std::uint32_t max_cycle = (symbols + 6) << 3;
  if (update_cycle > max_cycle) update_cycle = max_cycle;
  symbols_until_update = update_cycle;
}

LazIntegerDecoder::LazIntegerDecoder(std::uint32_t bits, std::uint32_t contexts, std::uint32_t bits_high)
    : bits_(bits), contexts_(contexts), bits_high_(bits_high) {
  if (bits_ != 0 && bits_ < 32) {
    corr_bits_ = bits_;
    corr_range_ = 1u << bits_;
    corr_min_ = -static_cast<std::int32_t>(corr_range_ / 2);
  } else {
    corr_bits_ = 32;
    corr_range_ = 0;
    corr_min_ = INT32_MIN;
  }
  m_bits_.assign(contexts_, LazSymbolModel(LazSymbolModel::Unset{}));
  bits_live_.assign(contexts_, 0);
  m_corrector_.assign(corr_bits_, LazSymbolModel(LazSymbolModel::Unset{}));
  corrector_live_.assign(corr_bits_, 0);
}

void LazIntegerDecoder::Reset() {
  std::fill(bits_live_.begin(), bits_live_.end(), static_cast<unsigned char>(0));
  m_corrector0_ = LazBitModel{};
  std::fill(corrector_live_.begin(), corrector_live_.end(), static_cast<unsigned char>(0));
  k_ = 0;
}

void LazMedian5::Add(std::int32_t v) {
  if (high_) {
    if (v < v_[2]) {
      v_[4] = v_[3];
      v_[3] = v_[2];
      if (v < v_[0]) {
        v_[2] = v_[1];
        v_[1] = v_[0];
        v_[0] = v;
      } else if (v < v_[1]) {
        v_[2] = v_[1];
        v_[1] = v;
      } else {
        v_[2] = v;
      }
    } else {
      if (v < v_[3]) {
        v_[4] = v_[3];
        v_[3] = v;
      } else {
        v_[4] = v;
      }
      high_ = false;
    }
  } else {
    if (v_[2] < v) {
      v_[0] = v_[1];
      v_[1] = v_[2];
      if (v_[4] < v) {
        v_[2] = v_[3];
        v_[3] = v_[4];
        v_[4] = v;
      } else if (v_[3] < v) {
        v_[2] = v_[3];
        v_[3] = v;
      } else {
        v_[2] = v;
      }
    } else {
      if (v_[1] < v) {
        v_[0] = v_[1];
        v_[1] = v;
      } else {
        v_[0] = v;
      }
      high_ = true;
    }
  }
}

}  // namespace voxfuse::io::detail
