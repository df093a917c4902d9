// Disparity against ground truth (Middlebury-style bad-pixel rates).
#pragma once

#include <voxfuse/stereo/image.hpp>

#include <cstddef>

namespace voxfuse::stereo {

struct DisparityErrors {
  std::size_t gt_pixels = 0;   ///< pixels with ground truth (gt > 0)
  std::size_t estimated = 0;   ///< of those, pixels with an estimate (> 0)
  std::size_t bad = 0;         ///< of gt_pixels: no estimate or |d - gt| > threshold
  double mean_abs_error = 0;   ///< over estimated pixels [px]
  /// bad / gt_pixels: the bad-k rate counting missing estimates as errors (0 when there is no ground truth).
  double BadRate() const { return gt_pixels ? static_cast<double>(bad) / static_cast<double>(gt_pixels) : 0.0; }
  double Density() const {
    return gt_pixels ? static_cast<double>(estimated) / static_cast<double>(gt_pixels) : 0.0;
  }
};

/// Compares `estimate` with `ground_truth` over the pixels where ground_truth > 0 (occluded ones included).
/// @throw voxfuse::Error when the sizes differ or threshold_px is not positive.
DisparityErrors EvaluateDisparity(const DisparityImage& estimate, const DisparityImage& ground_truth,
                                  double threshold_px);

}  // namespace voxfuse::stereo
