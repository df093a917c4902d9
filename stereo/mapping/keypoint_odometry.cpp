#include <voxfuse/stereo/keypoint_odometry.hpp>

#include "odometry_checks.hpp"
#include "trackers.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/normals.hpp>
#include <voxfuse/registration/cloud_prep.hpp>
#include <voxfuse/registration/tracking.hpp>

#include <chrono>
#include <cmath>

namespace voxfuse::stereo {

using detail::Since;

namespace {

recognition::DescriptorView View(const std::vector<recognition::ShotDescriptor>& d) {
  recognition::DescriptorView v;
  v.data = d.empty() ? nullptr : d.front().data();
  v.count = d.size();
  v.dim = recognition::kShotSize;
  return v;
}

/// Matches model (current) -> scene (previous) descriptors; with `mutual`, only pairs that are each other's
/// nearest. Ordered by scene index (MatchDescriptors' order), so deterministic.
std::vector<recognition::Correspondence> MatchShot(const std::vector<recognition::ShotDescriptor>& current,
                                                   const std::vector<recognition::ShotDescriptor>& previous,
                                                   const recognition::MatchConfig& config, bool mutual) {
  std::vector<recognition::Correspondence> forward =
      recognition::MatchDescriptors(View(current), View(previous), config);
  if (!mutual) return forward;
  recognition::MatchConfig one = config;
  one.max_matches_per_scene = 1;
  const std::vector<recognition::Correspondence> backward =
      recognition::MatchDescriptors(View(previous), View(current), one);
  std::vector<long> nearest_previous(current.size(), -1);
  for (const auto& c : backward) nearest_previous[c.scene_index] = static_cast<long>(c.model_index);
  std::vector<recognition::Correspondence> kept;
  for (const auto& c : forward)
    if (nearest_previous[c.model_index] == static_cast<long>(c.scene_index)) kept.push_back(c);
  return kept;
}

}  // namespace

const char* PipelineName(KeypointOdometryMode mode) {
  return mode == KeypointOdometryMode::kRegistration ? "RegistrationFromStereo" : "SparseRegistrationFromStereo";
}

namespace detail {

KeypointTracker::KeypointTracker(const RectifiedStereo& stereo, const KeypointOdometryConfig& config)
    : stereo_(stereo), config_(config) {
  const std::string name = std::string(PipelineName(config.mode)) + ": ";
  RequireOdometrySettings(PipelineName(config.mode), stereo, config.voxel_size_m, config.truncation_m,
                          config.pixel_stride, config.max_registration_depth_m, config.min_used_fraction);
  Require(config.cloud_voxel_m > 0 && std::isfinite(config.cloud_voxel_m), name + "cloud_voxel_m must be positive");
  Require(config.ransac.min_inliers >= 3, name + "ransac.min_inliers must be >= 3");
  const double r = config.cloud_voxel_m;
  const bool sparse = config.mode == KeypointOdometryMode::kSparseRegistration;
  if (!(config_.harris.radius_m > 0)) config_.harris.radius_m = 2.5 * r;
  if (!(config_.harris.non_max_radius_m > 0)) config_.harris.non_max_radius_m = 1.5 * r;
  if (sparse) {  // every salient point: the keypoint ICP needs their density more than their distinctiveness
    config_.harris.non_max_radius_m = 0.0;
    config_.harris.threshold = config.sparse_harris_threshold;
  }
  if (!(config_.shot.support_radius_m > 0)) config_.shot.support_radius_m = 12.0 * r;
  if (!(config_.ransac.inlier_threshold_m > 0)) config_.ransac.inlier_threshold_m = 2.0 * r;
  if (!(config_.icp.max_correspondence_distance_m > 0))
    config_.icp.max_correspondence_distance_m = (sparse ? 5.0 : 2.5) * r;
  if (!(config_.icp.final_correspondence_distance_m > 0))
    config_.icp.final_correspondence_distance_m =
        std::min((sparse ? 1.5 : 1.0) * r, config_.icp.max_correspondence_distance_m);
  if (config_.icp.max_iterations <= 0) config_.icp.max_iterations = sparse ? 50 : 15;
  if (!(config_.fallback_max_correspondence_m > 0)) config_.fallback_max_correspondence_m = 10.0 * r;
  config_.icp.source_voxel_m = config_.icp.target_voxel_m = 0.0;  // the clouds come downsampled
  config_.disparity.num_threads = config.num_threads;
  config_.fusion.num_threads = config.num_threads;
  config_.icp.num_threads = config.num_threads;
  config_.harris.num_threads = config.num_threads;
  config_.shot.num_threads = config.num_threads;
  config_.match.num_threads = config.num_threads;
  config_.ransac.num_threads = config.num_threads;
  previous_ = std::make_shared<KeypointOdometry::Keyframe>();
}

std::shared_ptr<const KeypointOdometry::Keyframe> KeypointTracker::BuildKeyframe(const StereoDepthFrame& depth,
                                                                                 KeypointOdometryFrame& frame) const {
  const bool sparse = config_.mode == KeypointOdometryMode::kSparseRegistration;
  // The cloud, its normals (PCA over 2.5 r, towards the camera) and the keypoints on it.
  auto keyframe = std::make_shared<KeypointOdometry::Keyframe>();
  KeypointOdometry::Keyframe& current = *keyframe;
  {
    PointCloud cloud;
    cloud.points = BackProjectDepth(depth.depth, stereo_.camera, config_.pixel_stride, config_.fusion.min_depth_m,
                                    std::min(config_.max_registration_depth_m, config_.fusion.max_depth_m));
    frame.cloud_points = cloud.size();
    current.dense = cloud.empty() ? PointCloud() : VoxelDownsample(cloud, config_.cloud_voxel_m);
  }
  frame.dense_points = current.dense.size();
  if (!current.dense.empty()) {
    NormalEstimationConfig normals;
    normals.radius_m = 2.5 * config_.cloud_voxel_m;
    normals.num_threads = config_.num_threads;
    EstimateNormals(current.dense, normals, Eigen::Vector3d::Zero());
    // Points without a plane (NaN normal) would poison Harris and SHOT: drop them.
    PointCloud kept;
    for (size_t i = 0; i < current.dense.size(); ++i)
      if (current.dense.normals[i].allFinite()) {
        kept.points.push_back(current.dense.points[i]);
        kept.normals.push_back(current.dense.normals[i]);
      }
    current.dense = std::move(kept);
  }
  if (current.dense.size() >= 3) {
    const std::vector<int> indices = recognition::Harris3D(current.dense, config_.harris);
    for (int i : indices) {
      current.keypoints.points.push_back(current.dense.points[static_cast<size_t>(i)]);
      current.keypoints.normals.push_back(current.dense.normals[static_cast<size_t>(i)]);
    }
    if (!sparse && !indices.empty()) {
      recognition::ShotResult shot = recognition::ComputeShot(current.dense, current.keypoints.points, config_.shot);
      frame.valid_descriptors = static_cast<size_t>(shot.num_valid);
      current.shot = std::move(shot.descriptors);
    }
  }
  // ICP fits its own planes (16 nearest points, core PcaOfNeighbours): the 2.5 r radius normals that suit the
  // descriptors are too noisy at 20 m, where they left kitti01's forward motion unconstrained (30 % drift against
  // 3 %). The descriptors are computed, so the clouds drop them.
  current.dense.normals.clear();
  current.keypoints.normals.clear();
  frame.keypoints = current.keypoints.size();
  return keyframe;
}

void KeypointTracker::Track(const std::shared_ptr<const KeypointOdometry::Keyframe>& keyframe,
                            const MotionModel& motion, KeypointOdometryFrame& frame) {
  current_ = keyframe;
  const KeypointOdometry::Keyframe& current = *keyframe;
  const KeypointOdometry::Keyframe& previous = *previous_;
  const bool sparse = config_.mode == KeypointOdometryMode::kSparseRegistration;
  // The reference is the pose of previous_; after lost frames the motion is applied once per frame since then.
  const Pose T_predicted = motion.Predicted();
  const Pose& T_world_last = motion.reference();
  const PointCloud& source = sparse ? current.keypoints : current.dense;
  const PointCloud& target = sparse ? previous.keypoints : previous.dense;
  if (motion.frames() == 0 || target.size() < 3 || source.size() < 3) {
    frame.tracked = motion.frames() == 0;
    frame.T_world_camera = T_predicted;
    return;
  }
  Pose T_previous_init = T_world_last.inverse() * T_predicted;
  if (!sparse && !current.shot.empty() && !previous.shot.empty()) {
    // model = current keypoints, scene = previous ones, so RANSAC's T_scene_model is T_previous_current.
    const std::vector<recognition::Correspondence> matches =
        MatchShot(current.shot, previous.shot, config_.match, config_.mutual_filter);
    frame.matches = matches.size();
    double distance = 0;
    for (const auto& m : matches) distance += std::sqrt(static_cast<double>(m.squared_distance));
    frame.mean_match_distance = matches.empty() ? 0.0 : distance / static_cast<double>(matches.size());
    if (matches.size() >= config_.ransac.min_inliers) {
      const recognition::RansacResult ransac = recognition::EstimatePoseRansac(
          current.keypoints.points, previous.keypoints.points, matches, config_.ransac);
      frame.ransac_inliers = ransac.inliers.size();
      frame.ransac_inlier_fraction = static_cast<double>(ransac.inliers.size()) / static_cast<double>(matches.size());
      frame.ransac_rmse_m = ransac.inlier_rmse_m;
      frame.ransac_success = ransac.success && ransac.inliers.size() >= config_.ransac.min_inliers &&
                             ransac.T_scene_model.matrix().allFinite();
      // The motion prior gates RANSAC: a car cannot change its per-frame motion by more than a few decimetres
      // or degrees between frames, while a wrong consensus on repeated structure can be a metre off.
      if (frame.ransac_success && motion.has_motion()) {
        const Pose change = T_previous_init.inverse() * ransac.T_scene_model;
        frame.ransac_gated = change.translation().norm() > config_.max_prediction_change_m ||
                             Eigen::AngleAxisd(change.rotation()).angle() > config_.max_prediction_change_rad;
      }
      if (frame.ransac_success && !frame.ransac_gated) T_previous_init = ransac.T_scene_model;
    }
  }
  IcpPointToPlaneConfig icp = config_.icp;
  // From the prediction the refinement needs the reach of the dense pipeline's derived ICP.
  if (!sparse && (!frame.ransac_success || frame.ransac_gated))
    icp.max_correspondence_distance_m =
        std::max(icp.max_correspondence_distance_m, config_.fallback_max_correspondence_m);
  frame.icp = IcpPointToPlane(source, target, T_previous_init, icp);
  frame.used_fraction = static_cast<double>(frame.icp.points_used) / static_cast<double>(source.size());
  frame.tracked = frame.used_fraction >= config_.min_used_fraction && frame.icp.T_target_source.matrix().allFinite();
  frame.T_world_camera = frame.tracked ? T_world_last * frame.icp.T_target_source : T_predicted;
}

void KeypointTracker::EndFrame(bool tracked) {
  if (tracked && current_) previous_ = current_;
  current_.reset();
}

}  // namespace detail

KeypointOdometry::KeypointOdometry(const RectifiedStereo& stereo, const KeypointOdometryConfig& config)
    : stereo_(stereo), tracker_(std::make_unique<detail::KeypointTracker>(stereo, config)) {
  config_ = tracker_->config();
  motion_ = detail::StartMotion(config.constant_velocity);
  volume_ = std::make_unique<Volume>(VolumeConfig{config.voxel_size_m, config.truncation_m});
}

KeypointOdometry::~KeypointOdometry() = default;

KeypointOdometryFrame KeypointOdometry::AddFrame(const GreyImage& left, const GreyImage& right) {
  detail::RequireFrameSize(PipelineName(config_.mode), stereo_, left);
  KeypointOdometryFrame frame;
  frame.index = motion_.frames();
  auto t0 = std::chrono::steady_clock::now();
  const StereoDepthFrame depth =
      ComputeStereoDepth(left, right, stereo_, config_.disparity, config_.fusion, config_.voxel_size_m, workspace_);
  frame.matched_fraction = depth.disparity.MatchedFraction();
  frame.seconds_disparity = Since(t0);

  t0 = std::chrono::steady_clock::now();
  const auto keyframe = tracker_->BuildKeyframe(depth, frame);
  frame.seconds_keypoints = Since(t0);

  t0 = std::chrono::steady_clock::now();
  tracker_->Track(keyframe, motion_, frame);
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
