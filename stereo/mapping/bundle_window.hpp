// AdjustmentFromStereo's back end: bundle adjustment of a window of stereo camera poses and the 3D points of the
// features tracked across it, on Ceres, with reprojection residuals in the left and right rectified images.
// Private to stereo_mapping.
#pragma once

#include <voxfuse/core/types.hpp>

#include <Eigen/Core>

#include <vector>

namespace voxfuse::stereo {

/// One stereo observation of a point: left pixel (u, v) and right column u_right of the rectified pair, all in
/// the geometric frame (the right column already corrected by the rig's disparity offset) [px].
struct BundleObservation {
  size_t pose = 0;     ///< index into the window's poses
  double u = 0, v = 0, u_right = 0;
  double scale = 1.0;  ///< the feature's pixel scale (1.2^octave): residuals are divided by it
  bool inlier = true;  ///< cleared by AdjustBundleWindow when the observation is rejected
};

/// A point tracked across the window: its world position (the start, then the estimate) and its observations.
struct BundleTrack {
  Eigen::Vector3d point_world = Eigen::Vector3d::Zero();
  std::vector<BundleObservation> observations;
};

struct BundleWindowConfig {
  int iterations = 10;        ///< Levenberg-Marquardt iterations per round (Ceres' max_num_iterations)
  double huber_px = 1.0;      ///< Huber threshold on an observation's stacked (u, v, u_right) residual [px]
  /// After the first round, observations whose residual exceeds this [px] are rejected and the window solved
  /// again (wrong tracks the Huber loss only down-weights); <= 0: one round.
  double outlier_px = 3.0;
};

struct BundleWindowResult {
  size_t observations = 0;  ///< inlier observations in the final round
  size_t points = 0;        ///< points with at least two inlier observations (the ones adjusted)
  size_t rejected = 0;      ///< observations rejected after the first round
  double initial_cost = 0, final_cost = 0;  ///< Ceres' robust cost (0.5 sum rho(|r|^2)) [px^2]
};

/// Adjusts poses[1..] (left camera to world; poses[0] is held fixed, it anchors the gauge) and the points of the
/// tracks with at least two inlier observations, minimising sum rho(|r|^2) over observations, r = (projection -
/// observation) / scale in the left and right images of a rectified rig (right = left shifted by `baseline`
/// along x). Deterministic: one thread, problem built in the tracks' order. Poses and points unchanged when no
/// track has two observations.
BundleWindowResult AdjustBundleWindow(std::vector<Pose>& poses, std::vector<BundleTrack>& tracks,
                                      const PinholeCamera& camera, double baseline,
                                      const BundleWindowConfig& config = {});

}  // namespace voxfuse::stereo
