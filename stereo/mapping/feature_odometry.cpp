#include <voxfuse/stereo/feature_odometry.hpp>

#include "feature_keyframe.hpp"
#include "odometry_checks.hpp"
#include "trackers.hpp"

#include <chrono>

namespace voxfuse::stereo {

using detail::Since;

FeatureOdometry::FeatureOdometry(const RectifiedStereo& stereo, const FeatureOdometryConfig& config)
    : stereo_(stereo), tracker_(std::make_unique<detail::FeatureTracker>(stereo, config)) {
  config_ = tracker_->config();
  if (config.window_size >= 2) window_ = std::make_unique<detail::FeatureWindow>(config_);
  motion_ = detail::StartMotion(config.constant_velocity);
  volume_ = std::make_unique<Volume>(VolumeConfig{config.voxel_size_m, config.truncation_m});
}

FeatureOdometry::~FeatureOdometry() = default;

FeatureOdometryFrame FeatureOdometry::AddFrame(const GreyImage& left, const GreyImage& right) {
  // The features check both images' sizes first (the message names them).
  FeatureOdometryFrame frame;
  frame.index = motion_.frames();
  auto t0 = std::chrono::steady_clock::now();
  const auto current = tracker_->Detect(left, right, frame);
  frame.seconds_features = Since(t0);

  t0 = std::chrono::steady_clock::now();
  const StereoDepthFrame depth =
      ComputeStereoDepth(left, right, stereo_, config_.disparity, config_.fusion, config_.voxel_size_m, workspace_);
  frame.matched_fraction = depth.disparity.MatchedFraction();
  frame.seconds_disparity = Since(t0);

  t0 = std::chrono::steady_clock::now();
  tracker_->Track(current, motion_, frame);
  if (frame.tracked && window_) window_->Refine(current, frame.index, frame);
  frame.seconds_motion = Since(t0);

  t0 = std::chrono::steady_clock::now();
  if (frame.tracked) {
    frame.integration = FuseStereoDepth(*volume_, depth, stereo_, frame.T_world_camera, config_.fusion);
    // with a window, the motion is measured between its two refined last poses
    motion_.Tracked(frame.T_world_camera, window_ ? window_->RefinedPrevious() : nullptr);
  } else {
    motion_.Lost();
  }
  tracker_->EndFrame(frame.tracked);
  frame.seconds_fusion = Since(t0);
  return frame;
}

}  // namespace voxfuse::stereo
