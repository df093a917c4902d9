#include <voxfuse/registration/tracking.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/registration/cloud_prep.hpp>

#include <cmath>

namespace voxfuse {

std::vector<Eigen::Vector3d> BackProjectDepth(const DepthImage& depth_m, const PinholeCamera& camera, int stride,
                                              double min_depth_m, double max_depth_m) {
  Require(depth_m.width == camera.width && depth_m.height == camera.height,
          "BackProjectDepth: depth image size differs from the camera");
  Require(stride > 0, "BackProjectDepth: stride must be positive");
  std::vector<Eigen::Vector3d> points;
  points.reserve(static_cast<size_t>(depth_m.width / stride + 1) * static_cast<size_t>(depth_m.height / stride + 1));
  for (int v = stride / 2; v < depth_m.height; v += stride) {
    for (int u = stride / 2; u < depth_m.width; u += stride) {
      const double z = depth_m(u, v);
      if (!std::isfinite(z) || z < min_depth_m || z > max_depth_m) continue;
      points.push_back(z * camera.RayDirection(u, v));
    }
  }
  return points;
}

FrameToModelTracker::FrameToModelTracker(Volume& volume, const TrackingConfig& config, const Pose& T_world_sensor_init)
    : volume_(volume), config_(config), T_world_last_(T_world_sensor_init) {
  Require(config.pixel_stride > 0, "TrackingConfig.pixel_stride must be positive");
  Require(config.scan_voxel_m >= 0.0, "TrackingConfig.scan_voxel_m must not be negative");
  Require(config.min_used_fraction >= 0.0 && config.min_used_fraction <= 1.0,
          "TrackingConfig.min_used_fraction must be in [0, 1]");
  Require(config.max_score_m >= 0.0, "TrackingConfig.max_score_m must not be negative");
}

TrackingFrameResult FrameToModelTracker::Register(const std::vector<Eigen::Vector3d>& points_sensor) {
  TrackingFrameResult frame;
  frame.frame_index = frames_;
  const Pose T_predicted = config_.constant_velocity ? T_world_last_ * T_last_previous_ : T_world_last_;
  frame.registration = RegisterToSdf(volume_, points_sensor, T_predicted, config_.registration);
  const RegistrationResult& r = frame.registration;
  const double max_score = config_.max_score_m > 0.0 ? config_.max_score_m : 0.5 * volume_.truncation_m();
  const double used_fraction =
      points_sensor.empty() ? 0.0 : static_cast<double>(r.points_used) / static_cast<double>(points_sensor.size());
  frame.tracked = r.points_used >= config_.min_points_used && used_fraction >= config_.min_used_fraction &&
                  r.score <= max_score && r.T_target_source.matrix().allFinite();
  if (frame.tracked) {
    frame.T_world_sensor = r.T_target_source;
    T_last_previous_ = T_world_last_.inverse() * frame.T_world_sensor;
    T_world_last_ = frame.T_world_sensor;
  } else {
    frame.T_world_sensor = T_predicted;
    T_last_previous_ = Pose::Identity();  // the motion model is no longer trusted
  }
  return frame;
}

TrackingFrameResult FrameToModelTracker::AddDepthFrame(const DepthImage& depth_m, const PinholeCamera& camera,
                                                       const RgbImage* color) {
  Require(depth_m.width == camera.width && depth_m.height == camera.height,
          "FrameToModelTracker: depth image size differs from the camera");
  TrackingFrameResult frame;
  if (frames_ == 0 || volume_.empty()) {
    frame.frame_index = frames_;
    frame.tracked = true;
    frame.T_world_sensor = T_world_last_;
  } else {
    const auto points = BackProjectDepth(depth_m, camera, config_.pixel_stride, config_.depth_integration.min_depth_m,
                                         config_.depth_integration.max_depth_m);
    frame = Register(points);
  }
  if (frame.tracked) {
    frame.integration =
        IntegrateDepth(volume_, depth_m, camera, frame.T_world_sensor, config_.depth_integration, color);
    frame.integrated = true;
  }
  ++frames_;
  return frame;
}

TrackingFrameResult FrameToModelTracker::AddScan(const PointCloud& points_sensor) {
  TrackingFrameResult frame;
  if (frames_ == 0 || volume_.empty()) {
    frame.frame_index = frames_;
    frame.tracked = true;
    frame.T_world_sensor = T_world_last_;
  } else {
    std::vector<Eigen::Vector3d> points;
    const PointCloud reduced =
        config_.scan_voxel_m > 0.0 ? VoxelDownsample(points_sensor, config_.scan_voxel_m) : PointCloud{};
    for (const auto& p : config_.scan_voxel_m > 0.0 ? reduced.points : points_sensor.points) {
      const double range = p.norm();
      if (std::isfinite(range) && range >= config_.scan_integration.min_range_m &&
          range <= config_.scan_integration.max_range_m)
        points.push_back(p);
    }
    frame = Register(points);
  }
  if (frame.tracked) {
    frame.integration = IntegrateScan(volume_, points_sensor, frame.T_world_sensor, config_.scan_integration);
    frame.integrated = true;
  }
  ++frames_;
  return frame;
}

}  // namespace voxfuse
