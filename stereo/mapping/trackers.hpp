// Internal to stereo_mapping: each odometry's tracking step on its own, between the shared depth step
// (ComputeStereoDepth) and fusion (FuseStereoDepth), with the motion bookkeeping in MotionModel. The odometry
// classes and the pipeline stages both run these, so each algorithm exists once.
#pragma once

#include <voxfuse/stereo/feature_odometry.hpp>
#include <voxfuse/stereo/icp_odometry.hpp>
#include <voxfuse/stereo/keypoint_odometry.hpp>
#include <voxfuse/stereo/motion_model.hpp>
#include <voxfuse/stereo/sdf_odometry.hpp>

#include "bundle_window.hpp"

#include <memory>

namespace voxfuse::stereo::detail {

/// The motion model an odometry starts with: its constant-velocity setting and lost-frame policy.
inline MotionModel StartMotion(bool constant_velocity, LostFramePolicy lost_frames = LostFramePolicy::kHoldLastTracked) {
  MotionModelConfig config;
  config.constant_velocity = constant_velocity;
  config.lost_frames = lost_frames;
  return MotionModel(config);
}

/// Mean confidence of the matched pixels (0 when none is).
double MeanMatchedConfidence(const DisparityResult& disparity);

/// The SDF tracker against the map volume, with its coarse twin volume.
class SdfTracker {
 public:
  /// @throw voxfuse::Error on invalid settings (named).
  SdfTracker(const RectifiedStereo& stereo, const SdfOdometryConfig& config);
  /// Fills the registration fields, tracked and T_world_camera of `frame`.
  void Track(const Volume& fine, const StereoDepthFrame& depth, const MotionModel& motion, SdfOdometryFrame& frame);
  /// A tracked frame is fused into the coarse twin (the fine volume is the map).
  void FuseCoarse(const StereoDepthFrame& depth, const Pose& T_world_camera);
  const SdfOdometryConfig& config() const { return config_; }

 private:
  RectifiedStereo stereo_;
  SdfOdometryConfig config_;
  std::unique_ptr<Volume> coarse_;
};

/// Point-to-plane ICP of each frame's cloud against the last tracked frame's.
class IcpTracker {
 public:
  IcpTracker(const RectifiedStereo& stereo, const IcpOdometryConfig& config);
  void Track(const StereoDepthFrame& depth, const MotionModel& motion, IcpOdometryFrame& frame);
  /// After the frame's outcome is final: a tracked frame's cloud becomes the reference.
  void EndFrame(bool tracked);
  const IcpOdometryConfig& config() const { return config_; }

 private:
  RectifiedStereo stereo_;
  IcpOdometryConfig config_;
  PointCloud previous_, current_;
};

/// Keypoint clouds (Harris 3D, SHOT in Registration mode) and their registration to the last tracked frame's.
class KeypointTracker {
 public:
  KeypointTracker(const RectifiedStereo& stereo, const KeypointOdometryConfig& config);
  /// Cloud, normals, keypoints and descriptors of a frame; fills the keypoint fields of `frame`.
  std::shared_ptr<const KeypointOdometry::Keyframe> BuildKeyframe(const StereoDepthFrame& depth,
                                                                  KeypointOdometryFrame& frame) const;
  /// Registration of `current` to the last tracked keyframe; fills the registration fields, tracked, T_world_camera.
  void Track(const std::shared_ptr<const KeypointOdometry::Keyframe>& current, const MotionModel& motion,
             KeypointOdometryFrame& frame);
  void EndFrame(bool tracked);
  const KeypointOdometryConfig& config() const { return config_; }

 private:
  RectifiedStereo stereo_;
  KeypointOdometryConfig config_;  ///< with the radii derived from cloud_voxel_m
  std::shared_ptr<const KeypointOdometry::Keyframe> previous_, current_;
};

/// A frame's ORB features, their left-right matches and triangulated points.
struct FeatureKeyframe;

/// ORB features + stereo triangulation, then temporal matching, F-RANSAC and PnP to the last tracked frame.
class FeatureTracker {
 public:
  FeatureTracker(const RectifiedStereo& stereo, const FeatureOdometryConfig& config);
  ~FeatureTracker();
  /// Features in both images, left-right matches along rows, triangulation; fills the feature fields.
  std::shared_ptr<const FeatureKeyframe> Detect(const GreyImage& left, const GreyImage& right,
                                                FeatureOdometryFrame& frame) const;
  /// Temporal matches, F-RANSAC, PnP from the previous tracked frame; fills the matching and PnP fields,
  /// tracked and T_world_camera.
  void Track(const std::shared_ptr<const FeatureKeyframe>& current, const MotionModel& motion,
             FeatureOdometryFrame& frame);
  void EndFrame(bool tracked);
  const FeatureOdometryConfig& config() const { return config_; }

 private:
  RectifiedStereo stereo_;
  FeatureOdometryConfig config_;
  std::shared_ptr<const FeatureKeyframe> previous_, current_;
};

/// EstimationFromStereo's window: the last window_size tracked frames' poses refined together from the 3D-3D
/// constraints between their features.
class FeatureWindow {
 public:
  explicit FeatureWindow(const FeatureOdometryConfig& config);
  ~FeatureWindow();
  /// Adds tracked frame `number` with its constraints to the frames before it and refines the window;
  /// frame.T_world_camera becomes the refined pose.
  void Refine(const std::shared_ptr<const FeatureKeyframe>& current, size_t number, FeatureOdometryFrame& frame);
  /// The refined pose of the tracked frame before the last one, if the window holds it.
  const Pose* RefinedPrevious() const;

 private:
  struct State;
  FeatureOdometryConfig config_;
  std::unique_ptr<State> state_;
};

/// AdjustmentFromStereo's window: the last window_size tracked frames' poses and the points of the features
/// tracked across them, bundle-adjusted on their left and right reprojections (bundle_window.hpp).
class FeatureBundle {
 public:
  /// `gate_px`: a new observation is kept only if the track's point, at the frame's pose before adjustment,
  /// reprojects within it (times the feature's scale) in both images [px].
  FeatureBundle(const RectifiedStereo& stereo, const FeatureOdometryConfig& config, const BundleWindowConfig& bundle,
                double gate_px);
  ~FeatureBundle();
  /// Adds tracked frame `number`: its features matched to those of the last window_links frames (extending
  /// their tracks), then the window adjusted; frame.T_world_camera becomes the adjusted pose.
  void Refine(const std::shared_ptr<const FeatureKeyframe>& current, size_t number, FeatureOdometryFrame& frame,
              BundleWindowResult& result);
  /// The adjusted pose of the tracked frame before the last one, if the window holds it.
  const Pose* RefinedPrevious() const;

 private:
  struct State;
  RectifiedStereo stereo_;
  FeatureOdometryConfig config_;
  BundleWindowConfig bundle_;
  double gate_px_;
  std::unique_ptr<State> state_;
};

}  // namespace voxfuse::stereo::detail
