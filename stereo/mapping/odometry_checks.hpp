// Internal to stereo_mapping: the checks and timing every stereo odometry pipeline shares.
#pragma once

#include <voxfuse/core/error.hpp>
#include <voxfuse/stereo/calibration.hpp>
#include <voxfuse/stereo/image.hpp>

#include <chrono>
#include <string>

namespace voxfuse::stereo::detail {

inline double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The settings every pipeline shares; `name` prefixes the message. @throw voxfuse::Error naming the setting.
inline void RequireOdometrySettings(const std::string& name, const RectifiedStereo& stereo, double voxel_size_m,
                                    double truncation_m, int pixel_stride, double max_registration_depth_m,
                                    double min_used_fraction) {
  Require(stereo.baseline > 0 && stereo.camera.fx > 0 && stereo.camera.width > 0 && stereo.camera.height > 0,
          name + ": invalid rectified camera (size, focal length and baseline must be positive)");
  Require(voxel_size_m > 0 && truncation_m >= voxel_size_m,
          name + ": need voxel_size_m > 0 and truncation_m >= voxel_size_m");
  Require(pixel_stride >= 1, name + ": pixel_stride must be >= 1");
  Require(max_registration_depth_m > 0, name + ": max_registration_depth_m must be positive");
  Require(min_used_fraction >= 0 && min_used_fraction <= 1, name + ": min_used_fraction must be in [0, 1]");
}

/// @throw voxfuse::Error when the left image is not the camera's size (the matcher checks the right one).
inline void RequireFrameSize(const std::string& name, const RectifiedStereo& stereo, const GreyImage& left) {
  Require(left.width == stereo.camera.width && left.height == stereo.camera.height,
          name + ": left image is " + std::to_string(left.width) + "x" + std::to_string(left.height) +
              ", the camera " + std::to_string(stereo.camera.width) + "x" + std::to_string(stereo.camera.height));
}

}  // namespace voxfuse::stereo::detail
