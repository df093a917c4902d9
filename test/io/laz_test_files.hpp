// Test/bench support: multi-chunk LAZ files built from a real single-chunk LAZ by repeating its chunk. Needs
// only a chunk-table *encoder* (the chunks are copied as they are), written here from the LAZ specification's
// description of the range coder, independently of the library's decoder.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace voxfuse::test {

// Adaptive range encoder with the models the LAZ chunk table uses (integer compressor, 32 bits, 2 contexts).
class LazTableEncoder {
 public:
  void Compress(std::int32_t prediction, std::int32_t real, int context) {
    const auto corr =
        static_cast<std::int32_t>(static_cast<std::uint32_t>(real) - static_cast<std::uint32_t>(prediction));
    // Magnitude class k: corrections 0, 1 are k = 0; k >= 1 holds [-(2^k - 1), -2^(k-1)] and [2^(k-1)+1, 2^k].
    std::uint32_t c1 =
        corr <= 0 ? static_cast<std::uint32_t>(-static_cast<std::int64_t>(corr)) : static_cast<std::uint32_t>(corr - 1);
    std::uint32_t k = 0;
    while (c1) {
      c1 >>= 1;
      ++k;
    }
    EncodeSymbol(bits_[context], k);
    if (k == 0) {
      EncodeBit(corr == 1 ? 1u : 0u);
      return;
    }
    const std::uint32_t c = corr < 0 ? static_cast<std::uint32_t>(corr + static_cast<std::int64_t>((1ull << k) - 1))
                                     : static_cast<std::uint32_t>(corr - 1);
    if (k <= 8) {
      EncodeSymbol(Corrector(k), c);
    } else {
      const std::uint32_t low = k - 8;
      EncodeSymbol(Corrector(k), c >> low);
      WriteBits(low, c & ((1u << low) - 1));
    }
  }

  std::string Done() {
    const std::uint32_t init = base_;
    bool another = true;
    if (length_ > 2 * kMin) {
      base_ += kMin;
      length_ = kMin >> 1;
    } else {
      base_ += kMin >> 1;
      length_ = kMin >> 9;
      another = false;
    }
    if (init > base_) Carry();
    Renorm();
    out_.append(another ? 3 : 2, '\0');  // what the decoder reads ahead
    return out_;
  }

 private:
  static constexpr std::uint32_t kMin = 0x01000000u;
  struct Model {
    explicit Model(std::uint32_t n = 2) : n(n), count(n, 1), dist(n, 0) {
      cycle = n;
      Update();
      until = cycle = (n + 6) >> 1;
    }
    void Update() {
      if ((total += cycle) > (1u << 15)) {
        total = 0;
        for (auto& c : count) total += (c = (c + 1) >> 1);
      }
      const std::uint32_t scale = 0x80000000u / total;
      std::uint32_t sum = 0;
      for (std::uint32_t k = 0; k < n; ++k) {
        dist[k] = (scale * sum) >> 16;
        sum += count[k];
      }
      cycle = (5 * cycle) >> 2;
      if (cycle > (n + 6) << 3) cycle = (n + 6) << 3;
      until = cycle;
    }
    std::uint32_t n, total = 0, cycle = 0, until = 0;
    std::vector<std::uint32_t> count, dist;
  };
  struct BitModel {
    std::uint32_t zeros = 1, total = 2, p0 = 1u << 12, until = 4, cycle = 4;
  };

  Model& Corrector(std::uint32_t k) {
    while (corrector_.size() < k) corrector_.emplace_back(1u << std::min<std::uint32_t>(corrector_.size() + 1, 8));
    return corrector_[k - 1];
  }
  void EncodeSymbol(Model& m, std::uint32_t sym) {
    const std::uint32_t init = base_;
    if (sym == m.n - 1) {  // the top symbol takes the rest of the interval
      const std::uint32_t x = m.dist[sym] * (length_ >> 15);
      base_ += x;
      length_ -= x;
    } else {
      length_ >>= 15;
      const std::uint32_t x = m.dist[sym] * length_;
      base_ += x;
      length_ = m.dist[sym + 1] * length_ - x;
    }
    if (init > base_) Carry();
    if (length_ < kMin) Renorm();
    ++m.count[sym];
    if (--m.until == 0) m.Update();
  }
  void EncodeBit(std::uint32_t bit) {
    BitModel& m = bit0_;
    const std::uint32_t x = m.p0 * (length_ >> 13);
    if (bit == 0) {
      length_ = x;
      ++m.zeros;
    } else {
      const std::uint32_t init = base_;
      base_ += x;
      length_ -= x;
      if (init > base_) Carry();
    }
    if (length_ < kMin) Renorm();
    if (--m.until == 0) {
      if ((m.total += m.cycle) > (1u << 13)) {
        m.total = (m.total + 1) >> 1;
        m.zeros = (m.zeros + 1) >> 1;
        if (m.zeros == m.total) ++m.total;
      }
      m.p0 = (m.zeros * (0x80000000u / m.total)) >> 18;
      m.cycle = (5 * m.cycle) >> 2;
      if (m.cycle > 64) m.cycle = 64;
      m.until = m.cycle;
    }
  }
  void WriteBits(std::uint32_t bits, std::uint32_t sym) {
    const std::uint32_t init = base_;
    base_ += sym * (length_ >>= bits);
    if (init > base_) Carry();
    if (length_ < kMin) Renorm();
  }
  void Carry() {
    size_t i = out_.size();
    while (i > 0 && static_cast<unsigned char>(out_[i - 1]) == 0xFF) out_[--i] = 0;
    if (i > 0) out_[i - 1] = static_cast<char>(static_cast<unsigned char>(out_[i - 1]) + 1);
  }
  void Renorm() {
    do {
      out_.push_back(static_cast<char>(base_ >> 24));
      base_ <<= 8;
    } while ((length_ <<= 8) < kMin);
  }

  std::uint32_t base_ = 0, length_ = 0xFFFFFFFFu;
  std::string out_;
  std::vector<Model> bits_ = std::vector<Model>(2, Model(33));
  std::vector<Model> corrector_;
  BitModel bit0_;
};

/// A LAZ file holding `copies` copies of the single chunk of `laz` (a real LAZ whose points form one chunk):
/// header point count scaled, the chunk table re-encoded, fixed chunks (chunk size = the chunk's points) or
/// variable ones. Decoding it must give `copies` copies of the original records.
inline std::string RepeatLazChunk(const std::string& laz, int copies, bool variable) {
  std::uint32_t point_offset, legacy;
  std::memcpy(&point_offset, laz.data() + 96, 4);
  std::memcpy(&legacy, laz.data() + 107, 4);
  std::uint64_t count = legacy;
  if (laz[25] >= 4 && legacy == 0) std::memcpy(&count, laz.data() + 247, 8);
  std::int64_t table;
  std::memcpy(&table, laz.data() + point_offset, 8);
  const std::string chunk = laz.substr(point_offset + 8, static_cast<size_t>(table) - point_offset - 8);

  std::string out = laz.substr(0, point_offset);
  const std::uint64_t total = count * static_cast<std::uint64_t>(copies);
  if (legacy != 0) {
    const auto total32 = static_cast<std::uint32_t>(total);
    std::memcpy(&out[107], &total32, 4);
  }
  if (laz[25] >= 4) std::memcpy(&out[247], &total, 8);
  // 1.4 EVLRs are dropped: their offset would move, and the points are what these files test.
  if (laz[25] >= 4) std::memset(&out[235], 0, 12);
  const size_t vlr = out.find("laszip encoded") - 2 + 54;
  const std::uint32_t chunk_size = variable ? 0xFFFFFFFFu : static_cast<std::uint32_t>(count);
  std::memcpy(&out[vlr + 12], &chunk_size, 4);

  const std::int64_t new_table = point_offset + 8 + static_cast<std::int64_t>(chunk.size()) * copies;
  out.append(reinterpret_cast<const char*>(&new_table), 8);
  for (int c = 0; c < copies; ++c) out += chunk;
  const std::uint32_t head[2] = {0, static_cast<std::uint32_t>(copies)};
  out.append(reinterpret_cast<const char*>(head), 8);
  LazTableEncoder enc;
  std::int32_t last_count = 0, last_bytes = 0;
  for (int c = 0; c < copies; ++c) {
    if (variable) {
      enc.Compress(last_count, static_cast<std::int32_t>(count), 0);
      last_count = static_cast<std::int32_t>(count);
    }
    enc.Compress(last_bytes, static_cast<std::int32_t>(chunk.size()), 1);
    last_bytes = static_cast<std::int32_t>(chunk.size());
  }
  out += enc.Done();
  return out;
}

}  // namespace voxfuse::test
