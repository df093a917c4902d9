// Portable random numbers for the outliers module: the std distributions differ between standard libraries, these
// do not, so a seed gives the same models and faults everywhere.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace voxfuse::outliers::detail {

class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  /// Uniform in [0, 1).
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Uniform integer in [lo, hi].
  long Integer(long lo, long hi) { return lo + static_cast<long>(Uniform() * static_cast<double>(hi - lo + 1)); }
  /// Standard normal (Box-Muller).
  double Normal() {
    const double u = 1.0 - Uniform();  // (0, 1]
    const double v = Uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(6.283185307179586 * v);
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace voxfuse::outliers::detail
