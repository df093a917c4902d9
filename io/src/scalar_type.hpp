// Internal: numeric field types of PCD / PLY records and conversion of raw bytes to double.
#pragma once

#include "file_util.hpp"

#include <cstdint>

namespace voxfuse::io::detail {

struct ScalarType {
  enum Kind { kInt, kUInt, kFloat } kind = kFloat;
  int size = 4;  ///< bytes: 1, 2, 4 or 8 (float: 4 or 8)
  bool Valid() const {
    return (kind == kFloat) ? (size == 4 || size == 8) : (size == 1 || size == 2 || size == 4 || size == 8);
  }
};

/// Value at `p` as double; `swap` for big-endian data on this little-endian host.
inline double LoadScalar(const char* p, ScalarType type, bool swap) {
  auto get = [&](auto tag) {
    using T = decltype(tag);
    T v = LoadAt<T>(p);
    return static_cast<double>(swap ? ByteSwapped(v) : v);
  };
  switch (type.kind) {
    case ScalarType::kFloat:
      return type.size == 4 ? get(float{}) : get(double{});
    case ScalarType::kInt:
      switch (type.size) {
        case 1:
          return get(std::int8_t{});
        case 2:
          return get(std::int16_t{});
        case 4:
          return get(std::int32_t{});
        default:
          return get(std::int64_t{});
      }
    case ScalarType::kUInt:
      switch (type.size) {
        case 1:
          return get(std::uint8_t{});
        case 2:
          return get(std::uint16_t{});
        case 4:
          return get(std::uint32_t{});
        default:
          return get(std::uint64_t{});
      }
  }
  return 0.0;
}

/// Raw 32 bits at `p` (packed colours are bit patterns, whatever their declared type).
inline std::uint32_t LoadBits32(const char* p, bool swap) {
  const auto v = LoadAt<std::uint32_t>(p);
  return swap ? ByteSwapped(v) : v;
}

/// Packed 0x00RRGGBB -> RGB in [0, 1].
inline Eigen::Vector3f UnpackRgb(std::uint32_t rgb) {
  return Eigen::Vector3f(static_cast<float>((rgb >> 16) & 0xffu), static_cast<float>((rgb >> 8) & 0xffu),
                         static_cast<float>(rgb & 0xffu)) /
         255.0f;
}

inline std::uint32_t PackRgb(const Eigen::Vector3f& c) {
  auto channel = [](float x) {
    const float clamped = x < 0.0f ? 0.0f : (x > 1.0f ? 1.0f : x);
    return static_cast<std::uint32_t>(clamped * 255.0f + 0.5f);
  };
  return (channel(c.x()) << 16) | (channel(c.y()) << 8) | channel(c.z());
}

}  // namespace voxfuse::io::detail
