// Internal: census signatures and the matching-cost volume of the voxfuse matcher.
#pragma once

#include <voxfuse/stereo/image.hpp>

#include "large_buffer.hpp"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace voxfuse::stereo::detail {

constexpr int kCensusWidth = 9;
constexpr int kCensusHeight = 7;
constexpr int kMaxCensusCost = kCensusWidth * kCensusHeight - 1;  ///< 62 bits differ at most
/// Cost of the padding disparities (num_disparities .. stride-1): above every real cost, so they never win.
constexpr std::uint8_t kPaddingCost = 255;

/// 9x7 census signature per pixel: bit i set when neighbour i is darker than the centre (62 bits; rows outside
/// the image repeat the border).
std::vector<std::uint64_t> CensusTransform(const GreyImage& image, int threads);

/// cost(x, y, d) = Hamming distance of left census at (x, y) and right census at (max(x - d, 0), y), for
/// d < num_disparities; stride = num_disparities rounded up to 16, padding cells hold kPaddingCost.
struct CostVolume {
  int width = 0;
  int height = 0;
  int num_disparities = 0;
  int stride = 0;
  std::uint8_t* cost = nullptr;  ///< [(y * width + x) * stride + d], owned by the caller's workspace
  const std::uint8_t* At(int x, int y) const {
    return cost + (static_cast<size_t>(y) * width + x) * static_cast<size_t>(stride);
  }
};

/// Cells (width * height * stride) a cost volume of this size needs.
std::size_t CostCells(int width, int height, int num_disparities);

/// Fills `storage` (at least CostCells cells, every one written) and returns the volume viewing it.
CostVolume CensusCostVolume(const GreyImage& left, const GreyImage& right, int num_disparities, int threads,
                            std::uint8_t* storage);

}  // namespace voxfuse::stereo::detail
