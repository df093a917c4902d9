#include <voxfuse/stereo/icp_odometry.hpp>

#include "odometry_checks.hpp"
#include "trackers.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/registration/cloud_prep.hpp>
#include <voxfuse/registration/tracking.hpp>

#include <chrono>

namespace voxfuse::stereo {

using detail::Since;

namespace detail {

IcpTracker::IcpTracker(const RectifiedStereo& stereo, const IcpOdometryConfig& config)
    : stereo_(stereo), config_(config) {
  RequireOdometrySettings("IcpOdometry", stereo, config.voxel_size_m, config.truncation_m, config.pixel_stride,
                          config.max_registration_depth_m, config.min_used_fraction);
  config_.disparity.num_threads = config.num_threads;
  config_.fusion.num_threads = config.num_threads;
  config_.icp.num_threads = config.num_threads;
}

void IcpTracker::Track(const StereoDepthFrame& depth, const MotionModel& motion, IcpOdometryFrame& frame) {
  current_ = PointCloud();
  current_.points = BackProjectDepth(depth.depth, stereo_.camera, config_.pixel_stride, config_.fusion.min_depth_m,
                                     std::min(config_.max_registration_depth_m, config_.fusion.max_depth_m));
  frame.cloud_points = current_.size();
  // The reference is the pose of previous_ (the last tracked frame); after lost frames the prediction applies
  // the motion once per frame since then.
  const Pose T_predicted = motion.Predicted();
  const Pose& T_world_last = motion.reference();
  if (motion.frames() == 0 || previous_.size() < 3) {
    frame.tracked = motion.frames() == 0;
    frame.T_world_camera = T_predicted;
    return;
  }
  const Pose T_previous_init = T_world_last.inverse() * T_predicted;
  frame.icp = IcpPointToPlane(current_, previous_, T_previous_init, config_.icp);
  const double source = config_.icp.source_voxel_m > 0
                            ? static_cast<double>(VoxelDownsample(current_, config_.icp.source_voxel_m).size())
                            : static_cast<double>(current_.size());
  frame.used_fraction = source > 0 ? static_cast<double>(frame.icp.points_used) / source : 0.0;
  frame.tracked = frame.used_fraction >= config_.min_used_fraction && frame.icp.T_target_source.matrix().allFinite();
  frame.T_world_camera = frame.tracked ? T_world_last * frame.icp.T_target_source : T_predicted;
}

void IcpTracker::EndFrame(bool tracked) {
  if (tracked) previous_ = std::move(current_);
  current_ = PointCloud();
}

}  // namespace detail

IcpOdometry::IcpOdometry(const RectifiedStereo& stereo, const IcpOdometryConfig& config)
    : stereo_(stereo), tracker_(std::make_unique<detail::IcpTracker>(stereo, config)) {
  config_ = tracker_->config();
  motion_ = detail::StartMotion(config.constant_velocity);
  volume_ = std::make_unique<Volume>(VolumeConfig{config.voxel_size_m, config.truncation_m});
}

IcpOdometry::~IcpOdometry() = default;

IcpOdometryFrame IcpOdometry::AddFrame(const GreyImage& left, const GreyImage& right) {
  detail::RequireFrameSize("IcpOdometry", stereo_, left);
  IcpOdometryFrame frame;
  frame.index = motion_.frames();
  auto t0 = std::chrono::steady_clock::now();
  const StereoDepthFrame depth =
      ComputeStereoDepth(left, right, stereo_, config_.disparity, config_.fusion, config_.voxel_size_m, workspace_);
  frame.matched_fraction = depth.disparity.MatchedFraction();
  frame.seconds_disparity = Since(t0);

  t0 = std::chrono::steady_clock::now();
  tracker_->Track(depth, motion_, frame);
  frame.seconds_registration = Since(t0);

  t0 = std::chrono::steady_clock::now();
  if (frame.tracked) {
    frame.integration = FuseStereoDepth(*volume_, depth, stereo_, frame.T_world_camera, config_.fusion);
    motion_.Tracked(frame.T_world_camera);
  } else {
    motion_.Lost();
  }
  tracker_->EndFrame(frame.tracked);
  frame.seconds_fusion = Since(t0);
  return frame;
}

}  // namespace voxfuse::stereo
