// Frame-to-model tracking: predict, register the new frame to the volume's SDF, fuse it at the estimate.
// Lives in the voxfuse::tracking library (registration + fusion).
#pragma once

#include <voxfuse/fusion/integrate_depth.hpp>
#include <voxfuse/fusion/integrate_scan.hpp>
#include <voxfuse/registration/register_to_sdf.hpp>

#include <vector>

namespace voxfuse {

struct TrackingConfig {
  SdfRegistrationConfig registration;  ///< point-to-SDF settings for every frame
  int pixel_stride = 4;                ///< back-project every n-th pixel in u and v for registration
  double scan_voxel_m = 0.0;           ///< lidar: voxel-downsample scan points for registration (0 = all) [m]
  bool constant_velocity = true;       ///< predict with the last inter-frame motion (else: the last pose)
  /// A frame is lost when fewer than this fraction of its registration points land in the observed band...
  double min_used_fraction = 0.15;
  size_t min_points_used = 200;              ///< ... or fewer than this many points are used ...
  double max_score_m = 0.0;                  ///< ... or the mean |sdf| exceeds this [m]; 0 = 0.5 * truncation
  DepthIntegrationConfig depth_integration;  ///< how tracked depth frames are fused
  ScanIntegrationConfig scan_integration;    ///< how tracked scans are fused
};

struct TrackingFrameResult {
  size_t frame_index = 0;
  bool tracked = false;                    ///< registration succeeded (always true for the first frame)
  bool integrated = false;                 ///< the frame was fused into the volume
  Pose T_world_sensor = Pose::Identity();  ///< estimate (for a lost frame: the prediction)
  RegistrationResult registration;         ///< empty for the first frame
  IntegrationStats integration;
};

/// Tracks a sequence of depth frames or lidar scans against, and into, one volume. The first frame is fused at
/// the initial pose (no registration). Lost frames are reported and not fused; the next frame is predicted from
/// the last tracked pose. Not thread-safe; each call is internally parallel (config num_threads fields).
class FrameToModelTracker {
 public:
  FrameToModelTracker(Volume& volume, const TrackingConfig& config = {},
                      const Pose& T_world_sensor_init = Pose::Identity());

  /// Depth frame (z in metres, 0 = invalid) from a pinhole camera, optionally with colour.
  /// @throw voxfuse::Error if the image size differs from the camera.
  TrackingFrameResult AddDepthFrame(const DepthImage& depth_m, const PinholeCamera& camera,
                                    const RgbImage* color = nullptr);
  /// Lidar scan, points in the sensor frame.
  TrackingFrameResult AddScan(const PointCloud& points_sensor);

  const Pose& T_world_sensor() const { return T_world_last_; }
  size_t frames() const { return frames_; }

 private:
  /// Registers `points_sensor` from the prediction; decides tracked / lost; updates the motion model.
  TrackingFrameResult Register(const std::vector<Eigen::Vector3d>& points_sensor);

  Volume& volume_;
  TrackingConfig config_;
  Pose T_world_last_;
  Pose T_last_previous_ = Pose::Identity();  ///< last inter-frame motion T_{k-1}^-1 T_k
  size_t frames_ = 0;
};

/// Every stride-th valid pixel of `depth_m` (within [min_depth_m, max_depth_m]) as a camera-frame point.
std::vector<Eigen::Vector3d> BackProjectDepth(const DepthImage& depth_m, const PinholeCamera& camera, int stride,
                                              double min_depth_m, double max_depth_m);

}  // namespace voxfuse
