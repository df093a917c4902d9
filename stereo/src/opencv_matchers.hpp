// Internal: cv::StereoBM / cv::StereoSGBM with DisparityConfig's settings.
#pragma once

#include <voxfuse/stereo/disparity.hpp>

#include <opencv2/core.hpp>

namespace voxfuse::stereo::detail {

/// `left`/`right`: CV_8UC1 (BM, SGBM) or CV_8UC3 (SGBM only). Invalid output pixels are 0.
DisparityResult OpenCvDisparity(const cv::Mat& left, const cv::Mat& right, const DisparityConfig& config);

}  // namespace voxfuse::stereo::detail
