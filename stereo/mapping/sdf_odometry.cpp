#include <voxfuse/stereo/sdf_odometry.hpp>

#include "odometry_checks.hpp"
#include "trackers.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/registration/tracking.hpp>

#include <chrono>
#include <cmath>

namespace voxfuse::stereo {

using detail::Since;

namespace detail {

double MeanMatchedConfidence(const DisparityResult& disparity) {
  double confidence = 0;
  size_t matched = 0;
  for (size_t i = 0; i < disparity.status.data.size(); ++i)
    if (disparity.status.data[i] == static_cast<std::uint8_t>(PixelStatus::kMatched))
      confidence += disparity.confidence.data[i], ++matched;
  return matched ? confidence / static_cast<double>(matched) : 0.0;
}

SdfTracker::SdfTracker(const RectifiedStereo& stereo, const SdfOdometryConfig& config)
    : stereo_(stereo), config_(config) {
  RequireOdometrySettings("SdfOdometry", stereo, config.voxel_size_m, config.truncation_m, config.pixel_stride,
                          config.max_registration_depth_m, config.min_used_fraction);
  config_.disparity.num_threads = config.num_threads;
  config_.fusion.num_threads = config.num_threads;
  config_.registration.num_threads = config.num_threads;
  if (config.coarse_scale > 1.0)
    coarse_ = std::make_unique<Volume>(
        VolumeConfig{config.voxel_size_m * config.coarse_scale, config.truncation_m * config.coarse_scale});
}

void SdfTracker::Track(const Volume& fine, const StereoDepthFrame& depth, const MotionModel& motion,
                       SdfOdometryFrame& frame) {
  const Pose T_predicted = motion.Predicted();
  if (motion.frames() == 0) {
    frame.tracked = true;
    frame.T_world_camera = motion.reference();
    return;
  }
  const std::vector<Eigen::Vector3d> points =
      BackProjectDepth(depth.depth, stereo_.camera, config_.pixel_stride, config_.fusion.min_depth_m,
                       std::min(config_.max_registration_depth_m, config_.fusion.max_depth_m));
  frame.registration_points = points.size();
  Pose T = T_predicted;
  if (coarse_ && (config_.coarse_every_frame || !motion.has_motion())) {
    SdfRegistrationConfig coarse = config_.registration;
    coarse.kernel.scale_m *= config_.coarse_scale;
    coarse.translation_eps_m *= config_.coarse_scale;
    frame.coarse = RegisterToSdf(*coarse_, points, T, coarse);
    if (frame.coarse.points_used >= 6 && frame.coarse.T_target_source.matrix().allFinite())
      T = frame.coarse.T_target_source;
  }
  frame.fine = RegisterToSdf(fine, points, T, config_.registration);
  frame.used_fraction =
      points.empty() ? 0.0 : static_cast<double>(frame.fine.points_used) / static_cast<double>(points.size());
  const double max_score = config_.max_score_m > 0 ? config_.max_score_m : 0.5 * config_.truncation_m;
  frame.tracked = frame.fine.points_used >= 6 && frame.used_fraction >= config_.min_used_fraction &&
                  frame.fine.score <= max_score && frame.fine.T_target_source.matrix().allFinite();
  frame.T_world_camera = frame.tracked ? frame.fine.T_target_source : T_predicted;
}

void SdfTracker::FuseCoarse(const StereoDepthFrame& depth, const Pose& T_world_camera) {
  if (coarse_) FuseStereoDepth(*coarse_, depth, stereo_, T_world_camera, config_.fusion);
}

}  // namespace detail

SdfOdometry::SdfOdometry(const RectifiedStereo& stereo, const SdfOdometryConfig& config)
    : stereo_(stereo),
      tracker_(std::make_unique<detail::SdfTracker>(stereo, config)),
      motion_(detail::StartMotion(config.constant_velocity, LostFramePolicy::kCoast)) {
  config_ = tracker_->config();
  fine_ = std::make_unique<Volume>(VolumeConfig{config.voxel_size_m, config.truncation_m});
}

SdfOdometry::~SdfOdometry() = default;

SdfOdometryFrame SdfOdometry::AddFrame(const GreyImage& left, const GreyImage& right) {
  detail::RequireFrameSize("SdfOdometry", stereo_, left);
  SdfOdometryFrame frame;
  frame.index = motion_.frames();
  auto t0 = std::chrono::steady_clock::now();
  const StereoDepthFrame depth =
      ComputeStereoDepth(left, right, stereo_, config_.disparity, config_.fusion, config_.voxel_size_m, workspace_);
  frame.matched_fraction = depth.disparity.MatchedFraction();
  frame.mean_confidence = detail::MeanMatchedConfidence(depth.disparity);
  frame.seconds_disparity = Since(t0);

  t0 = std::chrono::steady_clock::now();
  tracker_->Track(*fine_, depth, motion_, frame);
  frame.seconds_registration = Since(t0);

  t0 = std::chrono::steady_clock::now();
  if (frame.tracked) {
    frame.integration = FuseStereoDepth(*fine_, depth, stereo_, frame.T_world_camera, config_.fusion);
    tracker_->FuseCoarse(depth, frame.T_world_camera);
    motion_.Tracked(frame.T_world_camera);
  } else {
    motion_.Lost();
  }
  frame.seconds_fusion = Since(t0);
  return frame;
}

}  // namespace voxfuse::stereo
