// Internal: semi-global aggregation of a census cost volume over 8 paths.
#pragma once

#include "census.hpp"
#include "large_buffer.hpp"

#include <cstdint>
#include <memory>

namespace voxfuse::stereo::detail {

struct SgmPenalties {
  int p1 = 8;
  int p2 = 96;
  double p2_gradient_scale = 0.0;  ///< > 0: P2 / (1 + |dI| / scale), at least p1
};

/// Sum over 8 paths of the path costs L_r(p, d) (Hirschmueller 2008), same layout as the cost volume, as two
/// halves: `forward` holds the 4 paths coming from above and the left, `backward` the 4 from below and the
/// right (filled by two threads when threads >= 2). backward is null when it was added into forward.
struct AggregatedCosts {
  std::int16_t* forward = nullptr;
  std::int16_t* backward = nullptr;
};

/// `forward` and, when threads >= 2, `backward` hold the volume's cell count each (caller-owned; every cell is
/// written). Returns the views, backward null when threads < 2.
AggregatedCosts AggregateSgm(const CostVolume& costs, const GreyImage& left, const SgmPenalties& penalties,
                             int threads, std::int16_t* forward, std::int16_t* backward);

}  // namespace voxfuse::stereo::detail
