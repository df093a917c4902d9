// DetectPart as a sequence of named stages: prepare, describe, hypothesise, pre-score, refine, merge.
#include <voxfuse/recognition/detect.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/mesh.hpp>
#include <voxfuse/core/parallel.hpp>
#include <voxfuse/registration/cloud_prep.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

namespace voxfuse::recognition {

namespace {

// Seconds since `since`, which moves to now (one lap of a stopwatch).
double Lap(std::chrono::steady_clock::time_point& since) {
  const auto now = std::chrono::steady_clock::now();
  const double s = std::chrono::duration<double>(now - since).count();
  since = now;
  return s;
}

template <typename Config>
Config WithThreads(Config c, int threads) {
  c.num_threads = threads;
  return c;
}

KeypointConfig KeypointThreads(KeypointConfig c, int threads) {
  c.iss.num_threads = c.harris.num_threads = c.sift.num_threads = threads;
  return c;
}

// Points (with their normals/colors) whose coordinates and, when present, normals are finite.
PointCloud FiniteOnly(const PointCloud& in) {
  PointCloud out;
  out.T_cloud_sensor = in.T_cloud_sensor;
  const bool normals = in.HasNormals();
  const bool colors = in.colors.size() == in.points.size();
  out.points.reserve(in.points.size());
  if (normals) out.normals.reserve(in.points.size());
  if (colors) out.colors.reserve(in.points.size());
  for (size_t i = 0; i < in.points.size(); ++i) {
    if (!in.points[i].allFinite() || (normals && !in.normals[i].allFinite())) continue;
    out.points.push_back(in.points[i]);
    if (normals) out.normals.push_back(in.normals[i]);
    if (colors) out.colors.push_back(in.colors[i]);
  }
  return out;
}

// Cloud with unit normals everywhere: estimates them when missing and drops points where that fails.
PointCloud WithNormals(const PointCloud& in, const NormalEstimationConfig& config) {
  PointCloud cloud = FiniteOnly(in);
  if (cloud.HasNormals() || cloud.empty()) return cloud;
  if (EstimateNormals(cloud, config).num_invalid == 0) return cloud;
  return FiniteOnly(cloud);
}

// Stage 1, prepare: the scene's surface points (from the volume unless the scene gives a cloud), cropped to the
// region of interest, with normals.
PointCloud PrepareScene(const DetectionScene& scene, const DetectConfig& config, int threads) {
  PointCloud surface;
  if (scene.volume && scene.cloud.empty()) {
    SurfacePointsConfig sp;
    sp.min_weight = config.verification.min_weight;
    sp.num_threads = threads;
    surface = ExtractSurfacePoints(*scene.volume, sp);
  } else {
    surface = scene.cloud;
  }
  if (config.roi) surface = CropToRoi(surface, *config.roi).cloud;
  return WithNormals(surface, WithThreads(config.normals, threads));
}

// Keypoints of a cloud and their SHOT descriptors.
struct Features {
  std::vector<Eigen::Vector3d> keypoints;
  ShotResult shot;

  DescriptorView View() const {
    return {shot.descriptors.empty() ? nullptr : shot.descriptors.front().data(), shot.descriptors.size(),
            static_cast<size_t>(kShotSize)};
  }
};

std::vector<Eigen::Vector3d> DetectKeypointPositions(const PointCloud& cloud, const KeypointConfig& config,
                                                     int threads) {
  return Gather(cloud.points, DetectKeypoints(cloud, KeypointThreads(config, threads)));
}

// A pose of the model in the scene from one consistency group.
struct Hypothesis {
  Pose T_scene_model;
  size_t inliers = 0, group_size = 0;
  double prescore = 0.0;  ///< surface fraction minus free-space fraction of the quick refinement (volume scenes)
};

// Stage 2, hypothesise: descriptor matches, consistency groups (the max_groups largest), one RANSAC pose per
// group, each with its own seed so groups are independent of one another.
std::vector<Hypothesis> Hypothesise(const Features& model, const Features& scene, const DetectConfig& config,
                                    int threads, DetectStats& stats, std::chrono::steady_clock::time_point& clock) {
  const auto corr = MatchDescriptors(model.View(), scene.View(), WithThreads(config.match, threads));
  stats.correspondences = corr.size();
  stats.seconds_match = Lap(clock);
  auto groups =
      GroupGeometricConsistency(model.keypoints, scene.keypoints, corr, WithThreads(config.grouping, threads));
  stats.groups = groups.size();
  if (config.max_groups > 0 && groups.size() > config.max_groups) {
    std::stable_sort(groups.begin(), groups.end(), [](const CorrespondenceGroup& a, const CorrespondenceGroup& b) {
      return a.members.size() > b.members.size();
    });
    groups.resize(config.max_groups);
  }
  std::vector<Hypothesis> hyps;
  for (size_t g = 0; g < groups.size(); ++g) {
    RansacConfig rc = WithThreads(config.ransac, threads);
    rc.seed = config.ransac.seed + g;
    const auto r = EstimatePoseRansac(model.keypoints, scene.keypoints, corr, rc, groups[g].members);
    if (r.success) hyps.push_back({r.T_scene_model, r.inliers.size(), groups[g].members.size(), 0.0});
  }
  return hyps;
}

// Stage 3, pre-score (volume scenes): the few keypoint inliers of a group say little in a repetitive scene (the
// triplet flipped onto a flat underside collects as many), so every hypothesis gets a quick point-to-SDF
// refinement of a model subsample and is ranked by how well that subsample then fits. Then every scene ranks
// by the pre-score, RANSAC inliers and group size, and the best max_hypotheses are kept.
void PreScore(const DetectionScene& scene, const PointCloud& model, const DetectConfig& config, int threads,
              std::vector<Hypothesis>& hyps) {
  if (scene.volume && config.refine && config.prescore_points > 0 && !hyps.empty()) {
    Require(config.prescore_max_iterations >= 1, "DetectPart: prescore_max_iterations must be at least 1");
    std::vector<Eigen::Vector3d> sub;
    const size_t stride = std::max<size_t>(1, model.size() / config.prescore_points);
    for (size_t i = 0; i < model.size(); i += stride) sub.push_back(model.points[i]);
    SdfRegistrationConfig quick = WithThreads(config.sdf_refinement, threads);
    quick.subsampling_levels = {1};
    quick.max_iterations = std::min(quick.max_iterations, config.prescore_max_iterations);
    const VerificationConfig vc = WithThreads(config.verification, threads);
    for (auto& h : hyps) {
      const auto r = RegisterToSdf(*scene.volume, sub, h.T_scene_model, quick);
      if (r.points_used > 0) h.T_scene_model = r.T_target_source;
      const Instance i = ScoreInstance(scene, nullptr, sub, h.T_scene_model, vc);
      h.prescore = i.surface_fraction - i.free_space_fraction;
    }
  }
  std::stable_sort(hyps.begin(), hyps.end(), [](const Hypothesis& a, const Hypothesis& b) {
    if (a.prescore != b.prescore) return a.prescore > b.prescore;
    return a.inliers != b.inliers ? a.inliers > b.inliers : a.group_size > b.group_size;
  });
  if (config.max_hypotheses > 0 && hyps.size() > config.max_hypotheses) hyps.resize(config.max_hypotheses);
}

// Cloud scenes: the model points ICP uses, voxel-downsampled once (as IcpPointToPlane would on every call) and,
// over max_refinement_points, on a coarser grid enlarged until at most that many remain (spatially even,
// unlike a stride through the grid order).
std::vector<Eigen::Vector3d> RefinementSource(const PointCloud& model, double model_voxel_m, size_t cap) {
  std::vector<Eigen::Vector3d> down = model_voxel_m > 0.0 ? VoxelDownsample(model, model_voxel_m).points : model.points;
  double voxel = model_voxel_m > 0.0 ? model_voxel_m : 0.0;
  if (cap > 0 && down.size() > cap && voxel <= 0.0) {
    Eigen::AlignedBox3d box;
    for (const auto& p : model.points) box.extend(p);
    voxel = std::max(1e-6, box.diagonal().norm() / std::sqrt(static_cast<double>(cap)));
  }
  while (cap > 0 && down.size() > cap) {
    voxel *= std::max(1.05, std::sqrt(static_cast<double>(down.size()) / static_cast<double>(cap)));
    down = VoxelDownsample(model, voxel).points;
  }
  return down;
}

// Stage 4, refine and verify every hypothesis: the whole model on the SDF (volume scenes) or point-to-plane ICP
// against the whole scene on its kd-tree (cloud scenes, one hypothesis per thread, each serial inside, so one
// parallel region for the stage instead of several per ICP step). Every stage's result is independent of the
// thread count, so the instances are too. Poses with no model point near any surface are dropped.
std::vector<Instance> RefineAndVerify(const DetectionScene& scene, const PointCloud& surface, const KdTree& scene_tree,
                                      const PointCloud& model, const std::vector<Hypothesis>& hyps,
                                      const DetectConfig& config, int threads) {
  const IcpConfig icp_cfg = WithThreads(config.icp_refinement, threads);
  const std::vector<Eigen::Vector3d> icp_source =
      !scene.volume && config.refine ? RefinementSource(model, config.icp_model_voxel_m, config.max_refinement_points)
                                     : std::vector<Eigen::Vector3d>{};
  std::vector<std::optional<Instance>> refined(hyps.size());
  auto refine_one = [&](size_t k, int inner_threads) {
    const Hypothesis& h = hyps[k];
    Pose T = h.T_scene_model;
    if (config.refine) {
      const auto r =
          scene.volume
              ? RegisterToSdf(*scene.volume, model.points, T, WithThreads(config.sdf_refinement, inner_threads))
              : IcpPointToPlane(icp_source, surface, scene_tree, T, WithThreads(icp_cfg, inner_threads));
      if (r.points_used > 0) T = r.T_target_source;
    }
    Instance inst = ScoreInstance(scene, scene.volume ? nullptr : &scene_tree, model.points, T,
                                  WithThreads(config.verification, inner_threads));
    if (inst.surface_fraction <= 0.0) return;
    inst.inliers = h.inliers;
    inst.group_size = h.group_size;
    refined[k] = inst;
  };
  if (scene.volume) {
    for (size_t k = 0; k < hyps.size(); ++k) refine_one(k, threads);
  } else {
    const long long count = static_cast<long long>(hyps.size());
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
    for (long long k = 0; k < count; ++k) refine_one(static_cast<size_t>(k), 1);
  }
  std::vector<Instance> instances;
  for (const auto& r : refined)
    if (r) instances.push_back(*r);
  return instances;
}

bool RankBefore(const Instance& a, const Instance& b) {
  if (a.verified != b.verified) return a.verified;
  if (a.score != b.score) return a.score < b.score;
  return a.group_size > b.group_size;
}

// Stage 5, merge: rank the instances (verified first, then by score, then by group size) and keep the first of
// every set closer than merge_translation_m and merge_rotation_deg to an instance already kept.
std::vector<Instance> Merge(std::vector<Instance> instances, const DetectConfig& config) {
  std::stable_sort(instances.begin(), instances.end(), RankBefore);
  std::vector<Instance> merged;
  for (const auto& inst : instances) {
    bool duplicate = false;
    for (const auto& kept : merged)
      if ((kept.T_scene_model.translation() - inst.T_scene_model.translation()).norm() < config.merge_translation_m &&
          RotationDistanceDeg(kept.T_scene_model, inst.T_scene_model) < config.merge_rotation_deg)
        duplicate = true;
    if (!duplicate) merged.push_back(inst);
  }
  return merged;
}

}  // namespace

DetectResult DetectPart(const DetectionScene& scene, const PointCloud& model, const DetectConfig& config) {
  Require(!model.empty(), "DetectPart: the model cloud is empty");
  const int threads = ThreadCount(config.num_threads);
  auto clock = std::chrono::steady_clock::now();
  DetectResult result;
  DetectStats& st = result.stats;

  const PointCloud surface = PrepareScene(scene, config, threads);
  const PointCloud model_cloud = WithNormals(model, WithThreads(config.normals, threads));
  Require(!model_cloud.empty(), "DetectPart: the model has no finite points with normals");
  st.scene_points = surface.size();
  st.model_points = model_cloud.size();
  if (surface.size() < 3) return result;
  const KdTree scene_tree(surface.points);
  const KdTree model_tree(model_cloud.points);
  Features scene_f, model_f;
  scene_f.keypoints = DetectKeypointPositions(surface, config.scene_keypoints, threads);
  model_f.keypoints = DetectKeypointPositions(model_cloud, config.model_keypoints, threads);
  st.scene_keypoints = scene_f.keypoints.size();
  st.model_keypoints = model_f.keypoints.size();
  st.seconds_prepare = Lap(clock);
  const auto shot_cfg = WithThreads(config.shot, threads);
  scene_f.shot = ComputeShot(surface, scene_tree, scene_f.keypoints, shot_cfg);
  model_f.shot = ComputeShot(model_cloud, model_tree, model_f.keypoints, shot_cfg);
  st.seconds_shot = Lap(clock);

  std::vector<Hypothesis> hyps = Hypothesise(model_f, scene_f, config, threads, st, clock);
  PreScore(scene, model_cloud, config, threads, hyps);
  st.hypotheses = hyps.size();
  st.seconds_group = Lap(clock);

  std::vector<Instance> instances = RefineAndVerify(scene, surface, scene_tree, model_cloud, hyps, config, threads);
  st.seconds_refine = Lap(clock);
  result.instances = Merge(std::move(instances), config);
  return result;
}

}  // namespace voxfuse::recognition
