#include <voxfuse/recognition/detect.hpp>
#include <voxfuse/core/parallel.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/mesh.hpp>

#include <Eigen/Geometry>
#include <voxfuse/registration/cloud_prep.hpp>

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

namespace voxfuse::recognition {

namespace {

double Seconds(std::chrono::steady_clock::time_point& since) {
  const auto now = std::chrono::steady_clock::now();
  const double s = std::chrono::duration<double>(now - since).count();
  since = now;
  return s;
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

DescriptorView View(const ShotResult& shot) {
  return {shot.descriptors.empty() ? nullptr : shot.descriptors.front().data(), shot.descriptors.size(),
          static_cast<size_t>(kShotSize)};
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

bool RankBefore(const Instance& a, const Instance& b) {
  if (a.verified != b.verified) return a.verified;
  if (a.score != b.score) return a.score < b.score;
  return a.group_size > b.group_size;
}

}  // namespace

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

double RotationDistanceDeg(const Pose& a, const Pose& b) {
  const Eigen::Matrix3d R = a.linear().transpose() * b.linear();
  const double c = std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

namespace {

// ScoreInstance on either a volume or a cloud's kd-tree.
Instance Score(const Volume* volume, const KdTree* scene_tree, const std::vector<Eigen::Vector3d>& model,
               const Pose& T_scene_model, const VerificationConfig& config) {
  Instance inst;
  inst.T_scene_model = T_scene_model;
  const long long n = static_cast<long long>(model.size());
  // Per-point values, summed serially afterwards so the result does not depend on the thread count.
  std::vector<double> dist(model.size(), -1.0);  // -1 = unobserved / no scene point close enough
  std::vector<char> free_space(model.size(), 0);
  const int threads = ThreadCount(config.num_threads);
  if (volume) {
    const double free_m = config.free_space_m > 0.0 ? config.free_space_m : 0.5 * volume->truncation_m();
#pragma omp parallel num_threads(threads)
    {
      SdfSampler sampler(*volume);
#pragma omp for schedule(static)
      for (long long i = 0; i < n; ++i) {
        const auto s = sampler.Sample(T_scene_model * model[i], config.min_weight);
        if (!s) continue;
        dist[i] = std::abs(static_cast<double>(s->sdf_m));
        free_space[i] = s->sdf_m > free_m;
      }
    }
  } else {
    Require(scene_tree != nullptr, "ScoreInstance: a cloud scene needs its kd-tree");
    const double max_d = config.cloud_max_distance_m;
    // Bounded nearest-neighbour searches (exact: the nearest scene point within the cut-off). Model points come
    // in chunks of neighbouring points; within a chunk each search is bounded by the distance to the previous
    // point's match too, which can only exclude points farther than some scene point, so the answer is unchanged.
    const long long chunk = 256;
    const long long chunks = (n + chunk - 1) / chunk;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
    for (long long c = 0; c < chunks; ++c) {
      int previous = -1;
      for (long long i = c * chunk; i < std::min(n, (c + 1) * chunk); ++i) {
        double d2 = 0.0;
        const int j = scene_tree->Nearest(T_scene_model * model[i], max_d, previous, &d2);
        if (j < 0) continue;
        previous = j;
        dist[i] = std::sqrt(d2);
      }
    }
  }
  double sum = 0.0;
  size_t valid = 0, near = 0;
  for (double d : dist) {
    if (d < 0.0) continue;
    sum += d;
    ++valid;
    if (d <= config.near_surface_m) ++near;
  }
  inst.score = valid ? sum / static_cast<double>(valid) : std::numeric_limits<double>::infinity();
  const size_t free_count = static_cast<size_t>(std::count(free_space.begin(), free_space.end(), 1));
  const double total = std::max<double>(1.0, static_cast<double>(model.size()));
  inst.surface_fraction = static_cast<double>(near) / total;
  inst.free_space_fraction = static_cast<double>(free_count) / total;
  inst.verified = near > 0 && inst.score <= config.max_score_m && inst.surface_fraction >= config.min_surface_fraction &&
                  inst.free_space_fraction <= config.max_free_space_fraction;
  return inst;
}

}  // namespace

Instance ScoreInstance(const DetectionScene& scene, const KdTree* scene_tree, const std::vector<Eigen::Vector3d>& model,
                       const Pose& T_scene_model, const VerificationConfig& config) {
  return Score(scene.volume, scene_tree, model, T_scene_model, config);
}

std::vector<Instance> DetectPart(const DetectionScene& scene, const PointCloud& model, const DetectConfig& config,
                                 DetectStats* stats) {
  Require(!model.empty(), "DetectPart: the model cloud is empty");
  const int threads = ThreadCount(config.num_threads);
  const auto normals_cfg = WithThreads(config.normals, threads);
  auto clock = std::chrono::steady_clock::now();

  // Scene surface points with normals, cropped to the region of interest.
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
  surface = WithNormals(surface, normals_cfg);
  const PointCloud model_cloud = WithNormals(model, normals_cfg);
  Require(!model_cloud.empty(), "DetectPart: the model has no finite points with normals");
  DetectStats st;
  st.scene_points = surface.size();
  st.model_points = model_cloud.size();
  if (stats) *stats = st;
  if (surface.size() < 3) return {};

  const KdTree scene_tree(surface.points);
  const KdTree model_tree(model_cloud.points);
  const auto scene_kp = Gather(surface.points, DetectKeypoints(surface, KeypointThreads(config.scene_keypoints, threads)));
  const auto model_kp =
      Gather(model_cloud.points, DetectKeypoints(model_cloud, KeypointThreads(config.model_keypoints, threads)));
  st.scene_keypoints = scene_kp.size();
  st.model_keypoints = model_kp.size();
  st.seconds_prepare = Seconds(clock);
  const auto shot_cfg = WithThreads(config.shot, threads);
  const ShotResult scene_shot = ComputeShot(surface, scene_tree, scene_kp, shot_cfg);
  const ShotResult model_shot = ComputeShot(model_cloud, model_tree, model_kp, shot_cfg);
  st.seconds_shot = Seconds(clock);
  const auto corr = MatchDescriptors(View(model_shot), View(scene_shot), WithThreads(config.match, threads));
  st.correspondences = corr.size();
  st.seconds_match = Seconds(clock);
  auto groups = GroupGeometricConsistency(model_kp, scene_kp, corr, WithThreads(config.grouping, threads));
  st.groups = groups.size();
  if (config.max_groups > 0 && groups.size() > config.max_groups) {
    std::stable_sort(groups.begin(), groups.end(), [](const CorrespondenceGroup& a, const CorrespondenceGroup& b) {
      return a.members.size() > b.members.size();
    });
    groups.resize(config.max_groups);
  }

  // One RANSAC hypothesis per group, each with its own seed so groups are independent of one another.
  struct Hypothesis {
    Pose T;
    size_t inliers, group_size, order;
  };
  std::vector<Hypothesis> hyps;
  for (size_t g = 0; g < groups.size(); ++g) {
    RansacConfig rc = WithThreads(config.ransac, threads);
    rc.seed = config.ransac.seed + g;
    const auto r = EstimatePoseRansac(model_kp, scene_kp, corr, rc, groups[g].members);
    if (r.success) hyps.push_back({r.T_scene_model, r.inliers.size(), groups[g].members.size(), g});
  }
  // Volume scenes: the few keypoint inliers of a group say little in a repetitive scene (the triplet flipped
  // onto a flat underside collects as many), so every hypothesis gets a quick point-to-SDF refinement of a
  // subsampled model (at most ~2000 points, one coarse level) and is ranked by how well the whole model then
  // fits: fraction of model points on the surface minus the fraction in observed free space. Cloud scenes
  // keep the RANSAC ranking (ties and clouds: more inliers first).
  std::vector<double> prescore(hyps.size(), 0.0);
  for (size_t h = 0; h < hyps.size(); ++h) hyps[h].order = h;
  if (scene.volume && config.refine && !hyps.empty()) {
    std::vector<Eigen::Vector3d> sub;
    const size_t stride = std::max<size_t>(1, model_cloud.size() / 2000);
    for (size_t i = 0; i < model_cloud.size(); i += stride) sub.push_back(model_cloud.points[i]);
    SdfRegistrationConfig quick = WithThreads(config.sdf_refinement, threads);
    quick.subsampling_levels = {1};
    quick.max_iterations = std::min(quick.max_iterations, 10);
    const VerificationConfig vc = WithThreads(config.verification, threads);
    for (size_t h = 0; h < hyps.size(); ++h) {
      const auto r = RegisterToSdf(*scene.volume, sub, hyps[h].T, quick);
      if (r.points_used > 0) hyps[h].T = r.T_target_source;
      const Instance i = ScoreInstance(scene, nullptr, sub, hyps[h].T, vc);
      prescore[h] = i.surface_fraction - i.free_space_fraction;
    }
  }
  std::stable_sort(hyps.begin(), hyps.end(), [&](const Hypothesis& a, const Hypothesis& b) {
    if (prescore[a.order] != prescore[b.order]) return prescore[a.order] > prescore[b.order];
    return a.inliers != b.inliers ? a.inliers > b.inliers : a.group_size > b.group_size;
  });
  if (config.max_hypotheses > 0 && hyps.size() > config.max_hypotheses) hyps.resize(config.max_hypotheses);
  st.hypotheses = hyps.size();
  st.seconds_group = Seconds(clock);
  if (stats) *stats = st;

  // Cloud scenes: point-to-plane ICP against the whole scene on its kd-tree (no per-hypothesis crop or tree),
  // from the model voxel-downsampled once as IcpPointToPlane would do on every call.
  const IcpConfig icp_cfg = WithThreads(config.icp_refinement, threads);
  std::vector<Eigen::Vector3d> icp_source;
  if (!scene.volume && config.refine) {
    std::vector<Eigen::Vector3d> down = config.icp_model_voxel_m > 0.0
                                            ? VoxelDownsample(model_cloud, config.icp_model_voxel_m).points
                                            : model_cloud.points;
    const size_t cap = config.max_refinement_points;
    // Over the cap: a coarser voxel grid, enlarged until at most `cap` points remain (spatially even, unlike a
    // stride through the grid order).
    double voxel = config.icp_model_voxel_m > 0.0 ? config.icp_model_voxel_m : 0.0;
    if (cap > 0 && down.size() > cap && voxel <= 0.0) {
      Eigen::AlignedBox3d box;
      for (const auto& p : model_cloud.points) box.extend(p);
      voxel = std::max(1e-6, box.diagonal().norm() / std::sqrt(static_cast<double>(cap)));
    }
    while (cap > 0 && down.size() > cap) {
      voxel *= std::max(1.05, std::sqrt(static_cast<double>(down.size()) / static_cast<double>(cap)));
      down = VoxelDownsample(model_cloud, voxel).points;
    }
    icp_source = std::move(down);
  }

  // Refine and verify every hypothesis. Cloud scenes: one hypothesis per thread (each serial inside, so one
  // parallel region for the stage instead of several per ICP step); every stage's result is independent of the
  // thread count, so the instances are too.
  std::vector<std::optional<Instance>> refined(hyps.size());
  auto refine_one = [&](size_t k, int inner_threads) {
    const auto& h = hyps[k];
    Pose T = h.T;
    if (config.refine) {
      if (scene.volume) {
        const auto r = RegisterToSdf(*scene.volume, model_cloud.points, T,
                                     WithThreads(config.sdf_refinement, inner_threads));
        if (r.points_used > 0) T = r.T_target_source;
      } else {
        const auto r = IcpPointToPlane(icp_source, surface, scene_tree, T, WithThreads(icp_cfg, inner_threads));
        if (r.points_used > 0) T = r.T_target_source;
      }
    }
    Instance inst = Score(scene.volume, scene.volume ? nullptr : &scene_tree, model_cloud.points, T,
                          WithThreads(config.verification, inner_threads));
    if (inst.surface_fraction <= 0.0) return;  // no model point near any surface: not an instance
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
  st.seconds_refine = Seconds(clock);
  if (stats) *stats = st;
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

}  // namespace voxfuse::recognition
