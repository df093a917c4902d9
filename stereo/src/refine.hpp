// Internal: winner selection on aggregated costs and the post-processing of the voxfuse matcher.
#pragma once

#include "sgm.hpp"

#include <voxfuse/stereo/disparity.hpp>

#include <cstdint>

namespace voxfuse::stereo::detail {

/// Internal pixel states before hole filling.
enum State : std::uint8_t {
  kStateNone = 0,      ///< failed uniqueness or the left-right check with another right pixel claiming it
  kStateMatched = 1,
  kStateFilled = 2,
  kStateOccluded = 3,  ///< failed the left-right check and no right pixel sees it: hidden in the right image
};

struct Selection {
  DisparityImage disparity;  ///< [px], 0 where not matched
  Image<float> confidence;
  Image<std::uint8_t> state;  ///< State
};

/// Winner-take-all over the summed path costs, uniqueness check, right disparity from the same costs and the
/// left-right check, sub-pixel parabola.
Selection SelectDisparities(const AggregatedCosts& sums, const CostVolume& volume, const DisparityConfig& config,
                            int threads);

/// Removes 4-connected regions of matched pixels whose neighbours step by at most `range` and that hold at most
/// `max_size` pixels (they become kStateNone).
void RemoveSpeckles(DisparityImage& disparity, Image<std::uint8_t>& state, int max_size, double range);

/// Median over the matched pixels of a size x size window, for each matched pixel.
void MedianFilter(DisparityImage& disparity, const Image<std::uint8_t>& state, int size, int threads);

/// Hole filling along rows (see DisparityConfig::fill_holes); filled pixels get kStateFilled.
void FillHoles(DisparityImage& disparity, Image<std::uint8_t>& state, int threads);

}  // namespace voxfuse::stereo::detail
