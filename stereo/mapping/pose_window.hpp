// EstimationFromStereo's back end: least-squares refinement of a window of camera poses from 3D-3D constraints
// (the same stereo point seen from two frames of the window), each weighted by the two points' propagated stereo
// covariances. Private to stereo_mapping.
#pragma once

#include <voxfuse/core/types.hpp>

#include <Eigen/Core>

#include <vector>

namespace voxfuse::stereo {

/// Point p_a (in frame a's camera) and p_b (frame b's) of one physical point, with their covariances [m^2].
struct PointPairConstraint {
  size_t a = 0, b = 0;  ///< indices into the window's poses
  Eigen::Vector3d p_a, p_b;
  Eigen::Matrix3d cov_a, cov_b;
};

struct PoseWindowConfig {
  int iterations = 5;            ///< Gauss-Newton steps
  double huber_sigma = 2.0;      ///< Huber threshold on the Mahalanobis residual [sigma]
};

/// Refines poses[1..] (camera to world; poses[0] is held fixed, it anchors the gauge) minimising
/// sum rho(|T_a p_a - T_b p_b|^2 in (R_a C_a R_a^T + R_b C_b R_b^T)^-1) with Huber's rho, by Gauss-Newton on
/// left perturbations. Returns the final robust cost; poses unchanged when no constraint touches them.
double RefinePoseWindow(std::vector<Pose>& poses, const std::vector<PointPairConstraint>& constraints,
                        const PoseWindowConfig& config = {});

/// First-order covariance of the stereo point of left pixel (u, v) with disparity d (X = (u - cx) b / d,
/// Y = (v - cy) b fx / (fy d), Z = fx b / d) for pixel and disparity sigmas [px].
Eigen::Matrix3d StereoPointCovariance(double u, double v, double d, const PinholeCamera& camera, double baseline,
                                      double pixel_sigma, double disparity_sigma);

}  // namespace voxfuse::stereo
