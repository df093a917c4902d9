// Depth and 3D points from a disparity map, with the covariance each point inherits from the matching error.
#pragma once

#include <voxfuse/stereo/calibration.hpp>
#include <voxfuse/stereo/disparity.hpp>

#include <Eigen/Core>

#include <limits>
#include <vector>

namespace voxfuse::stereo {

/// Depth Z = fx * baseline / d [m] per pixel, 0 where d <= 0.
/// @throw voxfuse::Error when the map's size differs from the camera's or the baseline is not positive.
DepthImage DisparityToDepth(const DisparityImage& disparity, const RectifiedStereo& stereo);

/// 1-sigma depth error of a point at depth z [m] for a disparity error disparity_sigma [px]:
/// sigma_Z = z^2 * disparity_sigma / (fx * baseline) (first order; grows with the square of depth).
double DepthSigma(double z, const RectifiedStereo& stereo, double disparity_sigma);

struct StereoPointsConfig {
  double disparity_sigma_px = 0.5;  ///< 1-sigma of a matched disparity [px] (sub-pixel SGM on real images)
  double pixel_sigma_px = 0.3;      ///< 1-sigma of the left pixel position u and v [px]
  double min_disparity_px = 1.0;    ///< pixels with smaller disparity are skipped (too far to be useful) [px]
  double max_depth_m = std::numeric_limits<double>::infinity();  ///< points deeper are skipped [m]
  bool include_filled = false;      ///< also use PixelStatus::kFilled pixels (hole filling guesses)
  int stride = 1;                   ///< use every stride-th pixel in u and v, >= 1
};

/// Points in the left rectified camera frame (x right, y down, z forward) [m], one per used pixel, with the
/// covariance of each propagated from the errors of (u, v, d) through X = (u - cx) b / d,
/// Y = (v - cy) b fx / (fy d), Z = fx b / d (first order: Sigma = J diag(su^2, sv^2, sd^2) J^T).
struct StereoPoints {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Matrix3d> covariances;  ///< [m^2], symmetric positive definite
  std::vector<Eigen::Vector2i> pixels;       ///< (u, v) of each point in the left image
  PointCloud ToCloud() const;                ///< the points alone
};

/// @throw voxfuse::Error when the result's size differs from the camera's, the baseline is not positive, or a
/// setting is out of range (sigmas > 0, min_disparity_px >= 0, max_depth_m > 0, stride >= 1).
StereoPoints DisparityToPoints(const DisparityResult& disparity, const RectifiedStereo& stereo,
                               const StereoPointsConfig& config = {});

}  // namespace voxfuse::stereo
