#include <voxfuse/stereo/icp_odometry.hpp>

#include "odometry_checks.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/registration/cloud_prep.hpp>
#include <voxfuse/registration/tracking.hpp>

#include <chrono>

namespace voxfuse::stereo {

using detail::Since;

IcpOdometry::IcpOdometry(const RectifiedStereo& stereo, const IcpOdometryConfig& config)
    : stereo_(stereo), config_(config) {
  detail::RequireOdometrySettings("IcpOdometry", stereo, config.voxel_size_m, config.truncation_m, config.pixel_stride,
                                  config.max_registration_depth_m, config.min_used_fraction);
  config_.disparity.num_threads = config.num_threads;
  config_.fusion.num_threads = config.num_threads;
  config_.icp.num_threads = config.num_threads;
  volume_ = std::make_unique<Volume>(VolumeConfig{config.voxel_size_m, config.truncation_m});
}

IcpOdometry::~IcpOdometry() = default;

IcpOdometryFrame IcpOdometry::AddFrame(const GreyImage& left, const GreyImage& right) {
  detail::RequireFrameSize("IcpOdometry", stereo_, left);
  IcpOdometryFrame frame;
  frame.index = frames_;
  auto t0 = std::chrono::steady_clock::now();
  const StereoDepthFrame depth =
      ComputeStereoDepth(left, right, stereo_, config_.disparity, config_.fusion, config_.voxel_size_m, workspace_);
  frame.matched_fraction = depth.disparity.MatchedFraction();
  frame.seconds_disparity = Since(t0);

  t0 = std::chrono::steady_clock::now();
  PointCloud cloud;
  cloud.points = BackProjectDepth(depth.depth, stereo_.camera, config_.pixel_stride, config_.fusion.min_depth_m,
                                  std::min(config_.max_registration_depth_m, config_.fusion.max_depth_m));
  frame.cloud_points = cloud.size();
  // T_world_last_ is the pose of previous_ (the last tracked frame); after lost frames the motion is applied
  // once per frame since then.
  Pose T_predicted = T_world_last_;
  if (config_.constant_velocity)
    for (size_t k = 0; k <= lost_since_tracked_; ++k) T_predicted = T_predicted * T_last_previous_;
  if (frames_ == 0 || previous_.size() < 3) {
    frame.tracked = frames_ == 0;
    frame.T_world_camera = T_predicted;
  } else {
    const Pose T_previous_init = T_world_last_.inverse() * T_predicted;
    frame.icp = IcpPointToPlane(cloud, previous_, T_previous_init, config_.icp);
    const double source = config_.icp.source_voxel_m > 0 ? static_cast<double>(VoxelDownsample(cloud, config_.icp.source_voxel_m).size())
                                                         : static_cast<double>(cloud.size());
    frame.used_fraction = source > 0 ? static_cast<double>(frame.icp.points_used) / source : 0.0;
    frame.tracked = frame.used_fraction >= config_.min_used_fraction && frame.icp.T_target_source.matrix().allFinite();
    frame.T_world_camera = frame.tracked ? T_world_last_ * frame.icp.T_target_source : T_predicted;
  }
  frame.seconds_registration = Since(t0);

  t0 = std::chrono::steady_clock::now();
  if (frame.tracked) {
    frame.integration = FuseStereoDepth(*volume_, depth, stereo_, frame.T_world_camera, config_.fusion);
    if (frames_ > 0) {  // per-frame motion, spread over the frames lost in between
      const Pose step = T_world_last_.inverse() * frame.T_world_camera;
      T_last_previous_ = lost_since_tracked_ == 0 ? step : T_last_previous_;
    }
    T_world_last_ = frame.T_world_camera;
    previous_ = std::move(cloud);
    lost_since_tracked_ = 0;
  } else {
    ++lost_since_tracked_;
  }
  frame.seconds_fusion = Since(t0);
  ++frames_;
  return frame;
}

}  // namespace voxfuse::stereo
