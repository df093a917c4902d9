// Stereo depth into the map: matched-pixel depth with weights that follow stereo's error, fused into the TSDF
// volume through IntegrateDepth. Part of the voxfuse::stereo_mapping library (stereo + fusion + registration).
#pragma once

#include <voxfuse/core/volume.hpp>
#include <voxfuse/fusion/integrate_depth.hpp>
#include <voxfuse/stereo/depth.hpp>
#include <voxfuse/stereo/disparity.hpp>

namespace voxfuse::stereo {

struct StereoFusionConfig {
  double min_depth_m = 1.0;   ///< nearer matched pixels are not fused [m]
  double max_depth_m = 40.0;  ///< farther ones neither (sigma_z grows with z^2) [m]
  /// Inverse-variance weights; reference_sigma_m <= 0 means half the volume's voxel size.
  StereoWeightConfig weights{0.5, 0.0, 1.0 / 64.0};
  Weighting weighting = Weighting::kConstant;  ///< the sdf weighting combined with the pixel weights
  float max_weight = 64.0f;                     ///< weights saturate here (DepthIntegrationConfig::max_weight)
  int num_threads = 0;                          ///< 0 = OpenMP default; results do not depend on it
};

/// One rectified pair as fusion uses it.
struct StereoDepthFrame {
  DisparityResult disparity;
  DepthImage depth;      ///< matched pixels within [min_depth_m, max_depth_m] and weight > 0, 0 elsewhere [m]
  Image<float> weights;  ///< StereoDepthWeights of `depth` (0 where not fused)
};

/// Disparity (config.num_threads applies to it as well), depth of the matched pixels and their weights.
/// `voxel_size_m` sets the default reference sigma. @throw voxfuse::Error as ComputeDisparity / MatchedDepth.
StereoDepthFrame ComputeStereoDepth(const GreyImage& left, const GreyImage& right, const RectifiedStereo& stereo,
                                    const DisparityConfig& disparity, const StereoFusionConfig& config,
                                    double voxel_size_m, DisparityWorkspace& workspace);

/// Fuses a frame at T_world_camera (left rectified camera to world) with its per-pixel weights.
/// @throw voxfuse::Error as IntegrateDepth.
IntegrationStats FuseStereoDepth(Volume& volume, const StereoDepthFrame& frame, const RectifiedStereo& stereo,
                                 const Pose& T_world_camera, const StereoFusionConfig& config);

}  // namespace voxfuse::stereo
