// Internal: item decoders of the layered-chunked compressor (point formats 6-10). A layered chunk holds the
// first record raw, the chunk's point count, every item's layer sizes, then the layers: each attribute group is
// its own arithmetic-coded stream, so an attribute that never changes in the chunk costs nothing.
#pragma once

#include "laz_arith.hpp"
#include "laz_chunk.hpp"

#include <cstdint>
#include <memory>

namespace voxfuse::io::detail {

/// The bytes of a chunk after the raw first record, consumed in order.
struct LazChunkCursor {
  LazBytes bytes;
  std::uint32_t ReadU32() {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(bytes.Next()) << (8 * i);
    return v;
  }
  /// The next `n` bytes as their own stream. @throw LazOverrun when fewer remain.
  LazBytes Take(std::uint32_t n) {
    if (static_cast<size_t>(bytes.end - bytes.p) < n) throw LazOverrun{};
    LazBytes slice{bytes.p, bytes.p + n};
    bytes.p += n;
    return slice;
  }
};

class LazLayeredItem {
 public:
  virtual ~LazLayeredItem() = default;
  /// Reads this item's layer sizes (all items' sizes precede all layers).
  virtual void ReadSizes(LazChunkCursor& cursor) = 0;
  /// Takes this item's layers and starts their decoders; `first` is the item's bytes of the raw first record,
  /// `context` the scanner channel of the first point.
  virtual void Start(LazChunkCursor& cursor, const unsigned char* first, std::uint32_t context) = 0;
  /// Decodes the next record's bytes of this item. POINT14 updates `context` to the point's scanner channel.
  virtual void Read(unsigned char* out, std::uint32_t& context) = 0;
};

std::unique_ptr<LazLayeredItem> MakeLazPoint14();
std::unique_ptr<LazLayeredItem> MakeLazRgb14(bool nir);
std::unique_ptr<LazLayeredItem> MakeLazByte14(size_t count);

}  // namespace voxfuse::io::detail
