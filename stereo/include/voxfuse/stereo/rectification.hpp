// Stereo rectification of a calibrated rig (OpenCV stereoRectify + initUndistortRectifyMap underneath).
#pragma once

#include <voxfuse/stereo/calibration.hpp>
#include <voxfuse/stereo/image.hpp>

#include <utility>

namespace voxfuse::stereo {

struct RectificationConfig {
  /// OpenCV's free scaling: 0 keeps only pixels valid in both images (no black border), 1 keeps every source
  /// pixel (black corners). In [0, 1].
  double alpha = 0.0;
};

/// Everything needed to rectify a pair and to use the result.
struct Rectification {
  RectifiedStereo rectified;  ///< the shared pinhole model (same size as the raw images) and the baseline
  /// Rotations from each raw camera frame into its rectified frame: p_rect = R * p_raw. The rectified left
  /// camera is the raw left camera rotated by R_left (same optical centre).
  Eigen::Matrix3d R_left = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R_right = Eigen::Matrix3d::Identity();
  /// For each rectified pixel (u, v): where to sample the raw image [px], per camera.
  Image<float> left_map_x, left_map_y, right_map_x, right_map_y;
};

/// Rectifies `calibration` (zero-disparity convention: principal points made equal, d = u_left - u_right).
/// @throw voxfuse::Error when alpha is outside [0, 1], the resolutions differ or are not positive, or the
/// cameras are not side by side (|t_x| not the largest component of the left-to-right offset).
Rectification ComputeRectification(const StereoCalibration& calibration, const RectificationConfig& config = {});

/// Resamples one raw image through a rectification map (bilinear; outside the raw image 0).
/// @throw voxfuse::Error when the image size differs from the map's.
GreyImage Remap(const GreyImage& raw, const Image<float>& map_x, const Image<float>& map_y);

/// Rectifies a raw pair: {left, right}. @throw voxfuse::Error as Remap.
std::pair<GreyImage, GreyImage> RectifyPair(const Rectification& rectification, const GreyImage& left,
                                            const GreyImage& right);

}  // namespace voxfuse::stereo
