#include <voxfuse/stereo/rectification.hpp>

#include "cv_util.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace voxfuse::stereo {

namespace {

cv::Matx33d CameraMatrix(const PinholeCamera& c) { return {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1}; }

Image<float> FromMat(const cv::Mat& m) {
  Image<float> image(m.cols, m.rows);
  for (int v = 0; v < m.rows; ++v)
    for (int u = 0; u < m.cols; ++u) image(u, v) = m.at<float>(v, u);
  return image;
}

void Maps(const CameraCalibration& camera, const cv::Matx33d& R, const cv::Mat& P, Image<float>& map_x,
          Image<float>& map_y) {
  const cv::Size size(camera.pinhole.width, camera.pinhole.height);
  cv::Mat mx, my;
  cv::initUndistortRectifyMap(CameraMatrix(camera.pinhole), cv::Mat(camera.distortion, false), R, P, size, CV_32FC1,
                              mx, my);
  map_x = FromMat(mx);
  map_y = FromMat(my);
}

}  // namespace

Rectification ComputeRectification(const StereoCalibration& calibration, const RectificationConfig& config) {
  Require(config.alpha >= 0.0 && config.alpha <= 1.0, "rectification alpha must be in [0, 1]");
  const PinholeCamera& l = calibration.left.pinhole;
  const PinholeCamera& r = calibration.right.pinhole;
  Require(l.width > 0 && l.height > 0, "rectification: image size must be positive");
  Require(l.width == r.width && l.height == r.height, "rectification: the cameras' resolutions differ");
  // stereoRectify takes the pose of camera 1 in camera 2: p_right = R p_left + T.
  const Pose T_right_left = calibration.T_left_right().inverse();
  const Eigen::Vector3d t = T_right_left.translation();
  Require(std::abs(t.x()) > std::abs(t.y()) && std::abs(t.x()) > std::abs(t.z()),
          "rectification: the cameras are not side by side (left-to-right offset not mostly along x)");
  cv::Matx33d R;
  cv::Vec3d T(t.x(), t.y(), t.z());
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = T_right_left.linear()(i, j);
  cv::Mat R1, R2, P1, P2, Q;
  const cv::Size size(l.width, l.height);
  cv::stereoRectify(CameraMatrix(l), cv::Mat(calibration.left.distortion, false), CameraMatrix(r),
                    cv::Mat(calibration.right.distortion, false), size, R, T, R1, R2, P1, P2, Q,
                    cv::CALIB_ZERO_DISPARITY, config.alpha, size);

  Rectification out;
  PinholeCamera& camera = out.rectified.camera;
  camera.width = l.width;
  camera.height = l.height;
  camera.fx = P1.at<double>(0, 0);
  camera.fy = P1.at<double>(1, 1);
  camera.cx = P1.at<double>(0, 2);
  camera.cy = P1.at<double>(1, 2);
  // P2 = K [I | (Tx, 0, 0)] with Tx = -f b: the right camera sits at +b along the rectified x axis.
  out.rectified.baseline = -P2.at<double>(0, 3) / P2.at<double>(0, 0);
  Require(out.rectified.baseline > 0, "rectification: the right camera is not to the right of the left one");
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      out.R_left(i, j) = R1.at<double>(i, j);
      out.R_right(i, j) = R2.at<double>(i, j);
    }
  Maps(calibration.left, cv::Matx33d(R1), P1, out.left_map_x, out.left_map_y);
  Maps(calibration.right, cv::Matx33d(R2), P2, out.right_map_x, out.right_map_y);
  return out;
}

GreyImage Remap(const GreyImage& raw, const Image<float>& map_x, const Image<float>& map_y) {
  Require(map_x.width == map_y.width && map_x.height == map_y.height, "rectification maps differ in size");
  Require(raw.width == map_x.width && raw.height == map_x.height,
          "rectification: image of " + std::to_string(raw.width) + "x" + std::to_string(raw.height) +
              " px, the calibration is for " + std::to_string(map_x.width) + "x" + std::to_string(map_x.height));
  GreyImage out(map_x.width, map_x.height);
  cv::Mat dst = detail::Wrap(out);
  cv::remap(detail::Wrap(raw), dst, detail::Wrap(map_x), detail::Wrap(map_y), cv::INTER_LINEAR,
            cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

std::pair<GreyImage, GreyImage> RectifyPair(const Rectification& rectification, const GreyImage& left,
                                            const GreyImage& right) {
  return {Remap(left, rectification.left_map_x, rectification.left_map_y),
          Remap(right, rectification.right_map_x, rectification.right_map_y)};
}

}  // namespace voxfuse::stereo
