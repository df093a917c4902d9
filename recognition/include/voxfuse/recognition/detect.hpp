// Find a known part in a scene: keypoints + SHOT on model and scene, descriptor matching, geometric-
// consistency grouping, RANSAC pose per group, refinement (point-to-SDF on a volume, point-to-plane ICP on a
// cloud), verification by the distance of the transformed model to the scene surface.
#pragma once

#include <voxfuse/core/normals.hpp>
#include <voxfuse/core/volume.hpp>
#include <voxfuse/recognition/grouping.hpp>
#include <voxfuse/recognition/keypoints.hpp>
#include <voxfuse/recognition/matching.hpp>
#include <voxfuse/recognition/pose_estimation.hpp>
#include <voxfuse/recognition/roi.hpp>
#include <voxfuse/recognition/shot.hpp>
#include <voxfuse/registration/icp.hpp>
#include <voxfuse/registration/register_to_sdf.hpp>

#include <optional>
#include <vector>

namespace voxfuse::recognition {

/// What to search. Two shapes:
///  - a reconstructed map: `volume` set. The surface points come from ExtractSurfacePoints(*volume) (normal =
///    SDF gradient) unless `cloud` already holds them; refinement is RegisterToSdf on the volume and the score
///    is the mean |SDF| at the transformed model points.
///  - a plain cloud: `volume` null, `cloud` holds the points (NaNs allowed; normals estimated by PCA and
///    oriented to cloud.T_cloud_sensor, else the origin, when missing); refinement is point-to-plane ICP and
///    the score is the mean nearest-neighbour distance.
/// The volume is not owned and must outlive the call.
struct DetectionScene {
  const Volume* volume = nullptr;
  PointCloud cloud;

  static DetectionScene FromVolume(const Volume& volume) { return {&volume, {}}; }
  static DetectionScene FromCloud(PointCloud cloud) { return {nullptr, std::move(cloud)}; }
};

struct VerificationConfig {
  /// A transformed model point is "on the surface" within this distance [m] (|SDF| or nearest scene point); > 0.
  double near_surface_m = 0.005;
  /// Cloud scenes: nearest-neighbour distances enter the score only up to this distance [m] (the analogue of
  /// the volume's truncation: model points with no scene point this close are unobserved, not misplaced); > 0.
  double cloud_max_distance_m = 0.02;
  double max_score_m = 0.004;         ///< verified: score (mean |SDF| / mean NN distance) at most this [m]
  double min_surface_fraction = 0.5;  ///< verified: at least this fraction of model points on the surface, [0, 1]
  float min_weight = 1.0f;            ///< volume: SDF samples need this observation weight (>= 0)
  /// Volume scenes: a transformed model point whose SDF is above this [m] (with weight >= min_weight) lies in
  /// space the sensor saw through: it contradicts the map. 0 = half the volume's truncation distance.
  double free_space_m = 0.0;
  /// Volume scenes: verified needs at most this fraction of the model points in observed free space, [0, 1].
  /// A wrong pose usually puts part of the model in front of (or beside) the scene surfaces, where the map is
  /// free; the true pose only where the model is occluded in the scene.
  double max_free_space_fraction = 0.05;
  int num_threads = 0;  ///< 0 = all cores (DetectPart passes its own)
};

struct DetectConfig {
  /// Keypoint detector and settings for the scene and the model (CLI --keypoints sets both methods).
  KeypointConfig scene_keypoints;
  KeypointConfig model_keypoints;
  /// Normals for clouds that have none (plain-cloud scenes and models): PCA over radius_m [m], all neighbours.
  /// Ignored for volume scenes (the SDF gradient is the normal).
  NormalEstimationConfig normals;
  ShotConfig shot;          ///< SHOT support radius on both sides [m]
  MatchConfig match;        ///< squared descriptor distance threshold, matches per scene keypoint
  GroupingConfig grouping;  ///< consensus epsilon [m] and minimum group size
  /// Estimate a pose for at most this many groups, largest first (ties: grouping order); 0 = all. Bounds the
  /// time on scenes with many matches; the true group is among the largest.
  size_t max_groups = 2000;
  RansacConfig ransac;  ///< per-group RANSAC (inlier threshold [m], iterations; group g uses seed + g)
  /// Volume scenes, with `refine`: every RANSAC pose is pre-scored before the expensive refinement: a quick
  /// point-to-SDF refinement of a model subsample (every k-th model point, k = max(1, model points /
  /// prescore_points), so about this many points) on one level with every subsample point, then the fraction
  /// of the subsample on the surface minus the fraction in observed free space ranks the hypotheses (ties:
  /// more RANSAC inliers, then the larger group). 0 = no pre-score: hypotheses keep the RANSAC ranking, as
  /// cloud scenes always do.
  size_t prescore_points = 2000;
  /// Pre-score refinement steps: at most this many (and at most sdf_refinement.max_iterations); >= 1.
  int prescore_max_iterations = 10;
  /// Refine at most this many hypotheses (best pre-score, else most RANSAC inliers, first); 0 = all.
  size_t max_hypotheses = 16;
  bool refine = true;                    ///< false: report the RANSAC poses as they are (still scored)
  SdfRegistrationConfig sdf_refinement;  ///< volume scenes: refinement of the whole model on the SDF
  /// Cloud scenes: point-to-plane ICP of the model onto the scene, coarse-to-fine from 1 cm to 5 mm, 20 steps
  /// per stage, Tukey kernel at the stage distance, model voxel-downsampled to 4 mm.
  IcpConfig icp_refinement = [] {
    IcpConfig c;
    c.max_correspondence_distance_m = 0.01;
    c.final_correspondence_distance_m = 0.005;
    c.max_iterations = 20;
    c.kernel.type = RobustKernelType::kTukey;
    c.kernel.scale_m = 0.0;
    return c;
  }();
  double icp_model_voxel_m = 0.004;  ///< cloud scenes: the model is voxel-downsampled at this for ICP [m] (0 = off)
  /// Cloud scenes: ICP uses at most this many model points: the icp_model_voxel_m grid, coarsened
  /// until this many or fewer remain (spatially even); 0 = no cap. Verification still scores every model point.
  size_t max_refinement_points = 1000;
  VerificationConfig verification;
  std::optional<Roi> roi;  ///< keep only scene points inside this region
  /// Instances whose refined poses differ by less than both of these are one instance (the better is kept).
  double merge_translation_m = 0.02;  ///< [m], >= 0
  double merge_rotation_deg = 10.0;   ///< [deg], >= 0
  int num_threads = 0;                ///< 0 = all cores, passed to every stage; results do not depend on it
};

struct Instance {
  Pose T_scene_model = Pose::Identity();  ///< maps model points into the scene frame
  double score = 0.0;                     ///< mean |SDF| (volume) or mean truncated NN distance (cloud) [m]
  double surface_fraction = 0.0;          ///< model points within near_surface_m of the scene surface
  double free_space_fraction = 0.0;  ///< volume scenes: model points in observed free space (see VerificationConfig)
  size_t inliers = 0;                ///< RANSAC inliers of the group
  size_t group_size = 0;             ///< correspondences in the geometric-consistency group
  bool verified = false;             ///< passes both verification thresholds
};

/// Statistics of one run (sizes of the intermediate sets), for logs and tuning.
struct DetectStats {
  size_t scene_points = 0, model_points = 0;  ///< finite points with normals (scene after the ROI)
  size_t scene_keypoints = 0, model_keypoints = 0;
  size_t correspondences = 0, groups = 0;  ///< descriptor matches; consistency groups (before max_groups)
  size_t hypotheses = 0;                   ///< RANSAC poses refined (after max_hypotheses)
  /// Wall-clock seconds: surface + normals + keypoints, SHOT, matching, grouping + RANSAC + pre-score,
  /// refine + verify.
  double seconds_prepare = 0, seconds_shot = 0, seconds_match = 0, seconds_group = 0, seconds_refine = 0;
};

/// What DetectPart returns: the instances and the statistics of the run.
struct DetectResult {
  /// Every instance found, verified ones first, then by score (best first); duplicates merged.
  std::vector<Instance> instances;
  DetectStats stats;
};

/// Settings scaled to a scene resolution r (voxel size of a map, or point spacing of a cloud) [m], r > 0:
/// uniform keypoints every 3 r on the scene and 2 r on the model; ISS salient radius 6 r, non-max 1.5 r; Harris
/// radius 4 r, non-max 1.5 r, threshold 1e-5; SIFT finest scale r, contrast 1e-4, curvature radius 3 r. With
/// ISS, Harris or SIFT the model keeps uniform keypoints (2 r) and each scene descriptor keeps its 6 nearest
/// model matches. Normals 2 r, SHOT support 12 r, consensus epsilon and RANSAC inlier threshold 2 r, groups of
/// at least 5, 500 RANSAC iterations, cloud ICP from 4 r down to r, near-surface distance and maximum score r,
/// cloud distance cut-off 4 r. bench/recognition/RESULTS.md records how these were chosen.
/// @throw voxfuse::Error when resolution_m is not positive.
DetectConfig DetectConfigForResolution(double resolution_m, KeypointMethod method = KeypointMethod::kUniform);

/// Finds the model in the scene in five stages: prepare (surface points with normals, keypoints, SHOT on both),
/// hypothesise (matching, grouping, one RANSAC pose per group), pre-score (volume scenes), refine and verify,
/// merge duplicates. Deterministic for a fixed input and config, whatever num_threads.
/// @throw voxfuse::Error when the model is empty or a stage's config is invalid.
DetectResult DetectPart(const DetectionScene& scene, const PointCloud& model, const DetectConfig& config);

/// Scores a pose of the model in the scene as DetectPart's verification does (score and surface_fraction set,
/// `verified` from the thresholds; inliers and group_size zero). `scene_tree` must be built on scene.cloud's
/// points for a cloud scene (ignored for a volume scene).
Instance ScoreInstance(const DetectionScene& scene, const KdTree* scene_tree, const std::vector<Eigen::Vector3d>& model,
                       const Pose& T_scene_model, const VerificationConfig& config);

/// Rotation angle of a^-1 b [deg] (for merging and for evaluating against ground truth).
double RotationDistanceDeg(const Pose& a, const Pose& b);

}  // namespace voxfuse::recognition
