#include <voxfuse/stereo/evaluation.hpp>

#include <voxfuse/core/error.hpp>

#include <cmath>

namespace voxfuse::stereo {

DisparityErrors EvaluateDisparity(const DisparityImage& estimate, const DisparityImage& ground_truth,
                                  double threshold_px) {
  Require(threshold_px > 0, "disparity evaluation: threshold must be positive");
  Require(estimate.width == ground_truth.width && estimate.height == ground_truth.height,
          "disparity evaluation: estimate is " + std::to_string(estimate.width) + "x" +
              std::to_string(estimate.height) + ", ground truth " + std::to_string(ground_truth.width) + "x" +
              std::to_string(ground_truth.height));
  DisparityErrors e;
  double abs_sum = 0;
  for (size_t i = 0; i < ground_truth.data.size(); ++i) {
    const float gt = ground_truth.data[i];
    if (!(gt > 0.f)) continue;
    ++e.gt_pixels;
    const float d = estimate.data[i];
    if (!(d > 0.f)) {
      ++e.bad;
      continue;
    }
    ++e.estimated;
    const double error = std::abs(static_cast<double>(d) - gt);
    abs_sum += error;
    if (error > threshold_px) ++e.bad;
  }
  e.mean_abs_error = e.estimated ? abs_sum / static_cast<double>(e.estimated) : 0.0;
  return e;
}

}  // namespace voxfuse::stereo
