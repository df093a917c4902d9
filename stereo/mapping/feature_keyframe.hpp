// Internal to stereo_mapping: what the 2D-matching pipelines keep of a frame (ORB features, descriptors and
// triangulated points), and the OpenCV helpers their files share.
#pragma once

#include <voxfuse/stereo/image.hpp>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include <Eigen/Core>

#include <vector>

namespace voxfuse::stereo::detail {

struct FeatureKeyframe {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  std::vector<Eigen::Vector3d> points;       ///< per keypoint, in its camera frame
  std::vector<bool> has_point;               ///< keypoint was matched left-right and triangulated
  std::vector<Eigen::Matrix3d> covariances;  ///< of the points [m^2]
};

/// Descriptor matches from a's to b's triangulated features (ratio test + cross check); indices are keypoints'
/// (the window back ends' matching, feature_window.cpp).
std::vector<cv::DMatch> MatchPoints(const cv::Mat& da, const std::vector<bool>& ha, const cv::Mat& db,
                                    const std::vector<bool>& hb, double ratio, int max_distance);

inline cv::Mat Wrap(const GreyImage& image) {
  return cv::Mat(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.data.data()));
}

/// OpenCV's own thread pool follows num_threads for the call (its results do not depend on it).
class ScopedCvThreads {
 public:
  explicit ScopedCvThreads(int threads) : saved_(cv::getNumThreads()), active_(threads > 0) {
    if (active_) cv::setNumThreads(threads);
  }
  ~ScopedCvThreads() {
    if (active_) cv::setNumThreads(saved_);
  }
  ScopedCvThreads(const ScopedCvThreads&) = delete;
  ScopedCvThreads& operator=(const ScopedCvThreads&) = delete;

 private:
  int saved_;
  bool active_;
};

}  // namespace voxfuse::stereo::detail
