#include "opencv_matchers.hpp"

#include <voxfuse/core/parallel.hpp>

#include <opencv2/calib3d.hpp>

#include <cmath>

namespace voxfuse::stereo::detail {

namespace {
// cv::setNumThreads is process-wide: restore the caller's setting afterwards.
class OpenCvThreads {
 public:
  explicit OpenCvThreads(int threads) : previous_(cv::getNumThreads()) { cv::setNumThreads(threads); }
  ~OpenCvThreads() { cv::setNumThreads(previous_); }
  OpenCvThreads(const OpenCvThreads&) = delete;
  OpenCvThreads& operator=(const OpenCvThreads&) = delete;

 private:
  int previous_;
};
}  // namespace

DisparityResult OpenCvDisparity(const cv::Mat& left, const cv::Mat& right, const DisparityConfig& config) {
  const int speckle_range = static_cast<int>(std::lround(config.speckle_range));
  const int lr = config.lr_max_diff >= 0 ? config.lr_max_diff : -1;
  cv::Mat fixed;  // CV_16S, disparity * 16, (min disparity - 1) * 16 where invalid
  {
    OpenCvThreads scope(ThreadCount(config.num_threads));
    if (config.method == DisparityMethod::kOpenCvBm) {
      auto bm = cv::StereoBM::create(config.num_disparities, config.block_size);
      bm->setUniquenessRatio(config.uniqueness_percent);
      bm->setSpeckleWindowSize(config.speckle_window_px);
      bm->setSpeckleRange(speckle_range);
      bm->setDisp12MaxDiff(lr);
      bm->compute(left, right, fixed);
    } else {
      const int cn = left.channels(), area = config.block_size * config.block_size;
      const int p1 = config.sgbm_p1 > 0 ? config.sgbm_p1 : 8 * cn * area;
      const int p2 = config.sgbm_p2 > 0 ? config.sgbm_p2 : 32 * cn * area;
      auto sgbm = cv::StereoSGBM::create(0, config.num_disparities, config.block_size, p1, p2, lr, 0,
                                         config.uniqueness_percent, config.speckle_window_px, speckle_range,
                                         cv::StereoSGBM::MODE_HH);
      sgbm->compute(left, right, fixed);
    }
  }
  DisparityResult result;
  result.disparity = DisparityImage(left.cols, left.rows, 0.f);
  result.confidence = Image<float>(left.cols, left.rows, 0.f);
  result.status = Image<std::uint8_t>(left.cols, left.rows, static_cast<std::uint8_t>(PixelStatus::kNone));
  for (int v = 0; v < fixed.rows; ++v) {
    const auto* row = fixed.ptr<std::int16_t>(v);
    for (int u = 0; u < fixed.cols; ++u) {
      if (row[u] <= 0) continue;
      result.disparity(u, v) = static_cast<float>(row[u]) / 16.f;
      result.confidence(u, v) = 1.f;
      result.status(u, v) = static_cast<std::uint8_t>(PixelStatus::kMatched);
    }
  }
  return result;
}

}  // namespace voxfuse::stereo::detail
