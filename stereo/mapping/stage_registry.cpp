// The stage implementations a pipeline file can name. Adding one: a file with its Stage and factory (see
// stage_icp.cpp for a small one), its factory in stages.hpp, and one line here.
#include "stages.hpp"

#include <voxfuse/core/error.hpp>

namespace voxfuse::stereo {

const std::vector<StageImplementation>& StageImplementations() {
  static const std::vector<StageImplementation> table = {
      {"stereo_depth", "disparity (census + 8-path SGM, or OpenCV BM / SGBM), depth and weights of the matched pixels",
       detail::MakeStereoDepthStage},
      {"tsdf_fusion", "the frame's depth fused into the map volume at its pose (tracked frames only)",
       detail::MakeTsdfFusionStage},
      {"sdf_tracker", "the depth registered to the map volume itself (point-to-SDF, coarse twin volume first)",
       detail::MakeSdfTrackerStage},
      {"icp", "point-to-plane ICP of the whole stereo cloud against the last tracked frame's", detail::MakeIcpStage},
      {"harris3d_keypoints", "the downsampled stereo cloud, its Harris 3D keypoints and (descriptors: shot) SHOT",
       detail::MakeHarrisKeypointsStage},
      {"shot_ransac_registration",
       "SHOT matching (mutual) + RANSAC to the last tracked keypoints, then a short ICP on the dense clouds",
       detail::MakeShotRansacStage},
      {"keypoint_icp_registration", "ICP between the keypoint clouds of the frame and the last tracked one",
       detail::MakeKeypointIcpStage},
      {"orb_stereo_features", "ORB features on a grid, left-right matches along rows, triangulated points",
       detail::MakeOrbFeaturesStage},
      {"pnp", "matches to the last tracked frame, fundamental-matrix RANSAC, PnP RANSAC + refinement",
       detail::MakePnpStage},
      {"pose_window", "least squares over the last poses from the 3D-3D pairs between their features",
       detail::MakePoseWindowStage},
      {"elevation_fusion", "a tracked frame's stereo points into the elevation map (dem.tif), weighted by their "
       "height variance", detail::MakeElevationFusionStage},
      {"bundle_adjustment", "bundle adjustment (Ceres) of the last poses and their tracked features' points, stereo reprojection",
       detail::MakeBundleAdjustmentStage},
  };
  return table;
}

namespace detail {

const StereoFusionConfig& DepthSettings(const StageBuild& build, const char* who) {
  if (!build.depth || !build.disparity)
    throw Error(std::string(who) + " needs a depth stage (stereo_depth) before it");
  return *build.depth;
}

double RegistrationDepth(StageParameters& parameters, const StageBuild& build, double fallback) {
  const double z = parameters.Real("max_registration_depth_m", fallback, 0.0, 1e4);
  return z > 0 ? z : build.depth->max_depth_m;
}

}  // namespace detail
}  // namespace voxfuse::stereo
