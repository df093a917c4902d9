// DetectConfigForResolution: every length of the detection settings as a multiple of the scene resolution.
#include <voxfuse/recognition/detect.hpp>

#include <voxfuse/core/error.hpp>

namespace voxfuse::recognition {

DetectConfig DetectConfigForResolution(double r, KeypointMethod method) {
  Require(r > 0.0, "DetectConfigForResolution: resolution_m must be positive");
  DetectConfig c;
  for (auto* k : {&c.scene_keypoints, &c.model_keypoints}) {
    k->method = method;
    k->uniform.voxel_size_m = 3.0 * r;
    k->iss.salient_radius_m = 6.0 * r;
    k->iss.non_max_radius_m = 1.5 * r;
    k->harris.radius_m = 4.0 * r;
    k->harris.non_max_radius_m = 1.5 * r;
    k->harris.threshold = 1e-5;
    k->sift.min_scale_m = 1.0 * r;
    k->sift.signal_radius_m = 3.0 * r;
    k->sift.min_contrast = 1e-4;
  }
  c.model_keypoints.uniform.voxel_size_m = 2.0 * r;
  if (method != KeypointMethod::kUniform) {
    // The sparse detectors fire on the noise of a fused surface but hardly on a clean model (measured on the
    // engine, seed 1, exact-scan model: ISS 518 model vs 2920 scene keypoints, Harris 132 vs 2683), so the model
    // side (computed once, offline) keeps dense uniform keypoints: every scene keypoint has a model keypoint
    // within a resolution of its true counterpart. Its true match is often only the 2nd-6th nearest descriptor
    // (TSDF vs exact normals), so the 6 nearest are kept and grouping/verification pick the consistent ones.
    c.model_keypoints.method = KeypointMethod::kUniform;
    c.match.max_matches_per_scene = 6;
  }
  c.normals.radius_m = 2.0 * r;
  c.shot.support_radius_m = 12.0 * r;
  c.grouping.consensus_epsilon_m = 2.0 * r;
  // With consensus grouping one setting serves all four detectors (engine seeds 1-10, 10/10 each; the greedy
  // grouping needed groups of 3-4 and an 8 r SHOT for ISS and SIFT and still missed 1-2 engines each;
  // bench/recognition/RESULTS.md).
  c.grouping.min_group_size = 5;
  c.ransac.inlier_threshold_m = 2.0 * r;
  c.ransac.max_iterations = 500;
  c.icp_refinement.max_correspondence_distance_m = 4.0 * r;
  c.icp_refinement.final_correspondence_distance_m = 1.0 * r;
  c.verification.near_surface_m = r;
  c.verification.max_score_m = r;
  c.verification.cloud_max_distance_m = 4.0 * r;
  return c;
}

}  // namespace voxfuse::recognition
