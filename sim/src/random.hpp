// Internal: reproducible per-row random streams, independent of the thread that renders the row.
#pragma once

#include <cstdint>
#include <random>

namespace voxfuse::sim::detail {

/// SplitMix64 finaliser: a well-mixed 64-bit hash of its input.
inline std::uint64_t Mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// A generator for one (seed, frame, row) triple.
inline std::mt19937_64 RowGenerator(std::uint32_t seed, std::uint32_t frame, std::uint32_t row) {
  const std::uint64_t key = Mix64(Mix64(Mix64(seed) ^ frame) ^ (static_cast<std::uint64_t>(row) << 1));
  return std::mt19937_64(key);
}

}  // namespace voxfuse::sim::detail
