// Projective TSDF integration of a pinhole depth image (optionally with colour) into a Volume.
#pragma once

#include <voxfuse/core/volume.hpp>
#include <voxfuse/fusion/integration_config.hpp>

#include <limits>

namespace voxfuse {

struct DepthIntegrationConfig {
  double min_depth_m = 0.1;  ///< pixels with depth below this are invalid [m]
  double max_depth_m = 5.0;  ///< pixels with depth above this are invalid [m]
  Weighting weighting = Weighting::kConstant;
  float max_weight = 256.0f;   ///< weights saturate here, so later observations can overwrite old ones
  bool space_carving = false;  ///< also clear (set to +truncation) voxels in front of the band, back to min_depth
  int num_threads = 0;         ///< 0 = OpenMP default
  /// Optional world-space axis-aligned box [m], closed: only the 8^3 leaves whose voxel centres' bounding box
  /// (origin * voxel .. (origin + 7) * voxel per axis) meets [box_min_m, box_max_m] are created or updated, and
  /// those get exactly the updates an unbounded call gives them (a distributed tile fuses only its own region
  /// and equals the single volume there). Checked per leaf, so voxels of a leaf straddling the box's face are
  /// updated too. Default: unbounded (+-infinity; an infinite bound leaves that side open). Needs min <= max.
  Eigen::Vector3d box_min_m = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  Eigen::Vector3d box_max_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
};

/// Fuses one depth image (z-depth in metres, 0 / NaN / Inf = invalid) seen from T_world_camera.
///
/// Visits the 8^3 leaves that the truncation band [depth - truncation, depth + truncation] of the valid
/// pixels reaches (with space_carving: every leaf between min_depth and depth + truncation). Every voxel of
/// those leaves whose centre projects (nearest pixel) onto a valid pixel is updated with
/// sdf = (depth along the ray) - (distance of the voxel along the ray), clamped to +truncation, unless
/// sdf < -truncation (occluded: left alone). So every voxel of the band is updated, and free space is cleared
/// wherever a visited leaf reaches it. The update is the weighted running average of the TSDF (and of the
/// colour when `color` is given, which enables the volume's colour grid), the weight capped at max_weight.
/// Leaves are updated in parallel over OpenMP threads. Voxels never updated stay inactive; no empty leaf is
/// left behind.
/// `pixel_weight` (optional, same size as the depth image) scales every update from a pixel by that pixel's
/// weight (>= 0, 0 = the pixel is not fused), multiplied with the Weighting of its sdf: a sensor whose error
/// varies per pixel (stereo: sigma_z grows with z^2, see voxfuse::stereo::StereoDepthWeights) is averaged by
/// inverse variance. Weights below the volume's weight step (VoxelCodec::kWeightStep) are lost to rounding once
/// a voxel holds weight, so callers should normalise them to about 1 for their best pixels.
/// Deterministic: the result does not depend on num_threads, nor on the instruction set (on x86-64 the voxel
/// kernel runs 8 lanes wide when the CPU has AVX2, else 4 lanes with SSE2; the environment variable
/// VOXFUSE_NO_AVX2 forces the latter, and both compute the same values bit for bit).
/// @throw voxfuse::Error (before anything is written) when the depth, colour or weight size differs from the
/// camera, a weight is negative or not finite, the camera, pose, depth range or box (NaN, or min > max on an
/// axis) is invalid, or the viewing frustum leaves the volume's index range.
IntegrationStats IntegrateDepth(Volume& volume, const DepthImage& depth_m, const PinholeCamera& camera,
                                const Pose& T_world_camera, const DepthIntegrationConfig& config = {},
                                const RgbImage* color = nullptr, const Image<float>* pixel_weight = nullptr);

}  // namespace voxfuse
