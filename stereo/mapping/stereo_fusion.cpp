#include <voxfuse/stereo/stereo_fusion.hpp>

#include <voxfuse/core/error.hpp>

#include <cmath>

namespace voxfuse::stereo {

namespace {
StereoWeightConfig Weights(const StereoFusionConfig& config, double voxel_size_m) {
  StereoWeightConfig w = config.weights;
  if (!(w.reference_sigma_m > 0)) w.reference_sigma_m = 0.5 * voxel_size_m;
  return w;
}
}  // namespace

StereoDepthFrame ComputeStereoDepth(const GreyImage& left, const GreyImage& right, const RectifiedStereo& stereo,
                                    const DisparityConfig& disparity, const StereoFusionConfig& config,
                                    double voxel_size_m, DisparityWorkspace& workspace) {
  Require(config.min_depth_m > 0 && config.max_depth_m > config.min_depth_m,
          "stereo fusion: need 0 < min_depth_m < max_depth_m");
  Require(voxel_size_m > 0 && std::isfinite(voxel_size_m), "stereo fusion: voxel size must be positive");
  StereoDepthFrame frame;
  frame.disparity = ComputeDisparity(left, right, disparity, workspace);
  frame.depth = MatchedDepth(frame.disparity, stereo);
  for (float& z : frame.depth.data)
    if (z < config.min_depth_m || z > config.max_depth_m) z = 0.f;
  frame.weights = StereoDepthWeights(frame.depth, stereo, Weights(config, voxel_size_m));
  // Pixels too far to count are dropped from the depth too, so fusion does not visit their leaves.
  for (size_t i = 0; i < frame.depth.data.size(); ++i)
    if (!(frame.weights.data[i] > 0.f)) frame.depth.data[i] = 0.f;
  return frame;
}

IntegrationStats FuseStereoDepth(Volume& volume, const StereoDepthFrame& frame, const RectifiedStereo& stereo,
                                 const Pose& T_world_camera, const StereoFusionConfig& config) {
  DepthIntegrationConfig integration;
  integration.min_depth_m = config.min_depth_m;
  integration.max_depth_m = config.max_depth_m;
  integration.weighting = config.weighting;
  integration.max_weight = config.max_weight;
  integration.num_threads = config.num_threads;
  return IntegrateDepth(volume, frame.depth, stereo.camera, T_world_camera, integration, nullptr, &frame.weights);
}

}  // namespace voxfuse::stereo
