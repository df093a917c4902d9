#include <voxfuse/recognition/global_registration.hpp>
#include <voxfuse/core/parallel.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/registration/cloud_prep.hpp>

#include <omp.h>

#include <algorithm>
#include <map>

namespace voxfuse::recognition {

namespace {

PointCloud Prepare(const PointCloud& in, const GlobalRegistrationConfig& config, int threads) {
  PointCloud finite;
  finite.T_cloud_sensor = in.T_cloud_sensor;
  const bool normals = in.HasNormals();
  for (size_t i = 0; i < in.size(); ++i) {
    if (!in.points[i].allFinite() || (normals && !in.normals[i].allFinite())) continue;
    finite.points.push_back(in.points[i]);
    if (normals) finite.normals.push_back(in.normals[i]);
  }
  PointCloud cloud = config.voxel_m > 0.0 ? VoxelDownsample(finite, config.voxel_m) : finite;
  cloud.colors.clear();
  if (!cloud.HasNormals()) {
    NormalEstimationConfig nc = config.normals;
    nc.num_threads = threads;
    EstimateNormals(cloud, nc);
  }
  PointCloud out;
  out.T_cloud_sensor = cloud.T_cloud_sensor;
  for (size_t i = 0; i < cloud.size(); ++i)
    if (cloud.normals[i].allFinite() && cloud.normals[i].norm() > 0.5) {
      out.points.push_back(cloud.points[i]);
      out.normals.push_back(cloud.normals[i]);
    }
  return out;
}

DescriptorView View(const ShotResult& shot) {
  return {shot.descriptors.empty() ? nullptr : shot.descriptors.front().data(), shot.descriptors.size(),
          static_cast<size_t>(kShotSize)};
}

}  // namespace

RegistrationResult GlobalRegistration(const PointCloud& source_in, const PointCloud& target_in,
                                      const GlobalRegistrationConfig& config) {
  Require(!source_in.empty() && !target_in.empty(), "GlobalRegistration: empty source or target cloud");
  const int threads = ThreadCount(config.num_threads);
  const PointCloud source = Prepare(source_in, config, threads);
  const PointCloud target = Prepare(target_in, config, threads);
  RegistrationResult result;
  if (source.size() < 3 || target.size() < 3) return result;

  KeypointConfig kc = config.keypoints;
  kc.iss.num_threads = kc.harris.num_threads = kc.sift.num_threads = threads;
  const auto source_kp = Gather(source.points, DetectKeypoints(source, kc));
  const auto target_kp = Gather(target.points, DetectKeypoints(target, kc));
  ShotConfig sc = config.shot;
  sc.num_threads = threads;
  const ShotResult source_shot = ComputeShot(source, KdTree(source.points), source_kp, sc);
  const ShotResult target_shot = ComputeShot(target, KdTree(target.points), target_kp, sc);

  // "model" = source, "scene" = target: a correspondence maps a source keypoint to a target keypoint.
  MatchConfig mc = config.match;
  mc.num_threads = threads;
  std::vector<Correspondence> corr = MatchDescriptors(View(source_shot), View(target_shot), mc);
  if (config.mutual_filter) {
    const auto back = MatchDescriptors(View(target_shot), View(source_shot), mc);  // model = target here
    std::map<size_t, size_t> source_to_target;  // source keypoint -> its nearest target keypoint
    for (const auto& c : back) source_to_target[c.scene_index] = c.model_index;
    std::vector<Correspondence> mutual;
    for (const auto& c : corr) {
      const auto it = source_to_target.find(c.model_index);
      if (it != source_to_target.end() && it->second == c.scene_index) mutual.push_back(c);
    }
    corr.swap(mutual);
  }

  RansacConfig rc = config.ransac;
  rc.num_threads = threads;
  RansacResult best;
  if (config.use_grouping) {
    const auto groups = GroupGeometricConsistency(source_kp, target_kp, corr, config.grouping);
    for (size_t g = 0; g < groups.size(); ++g) {
      RansacConfig grc = rc;
      grc.seed = rc.seed + g;
      const auto r = EstimatePoseRansac(source_kp, target_kp, corr, grc, groups[g].members);
      if (r.success && (!best.success || r.inliers.size() > best.inliers.size())) best = r;
    }
  } else {
    best = EstimatePoseRansac(source_kp, target_kp, corr, rc);
  }
  if (!best.success) return result;

  result.T_target_source = best.T_scene_model;
  result.points_used = best.inliers.size();
  result.score = best.inlier_rmse_m;
  result.rmse = best.inlier_rmse_m;
  result.converged = true;
  if (!config.refine) return result;
  IcpPointToPlaneConfig ic = config.icp;
  ic.num_threads = threads;
  RegistrationResult icp = IcpPointToPlane(source, target, best.T_scene_model, ic);
  if (icp.points_used == 0) return result;
  return icp;
}

GlobalRegistrationConfig GlobalRegistrationConfigForResolution(double resolution_m) {
  Require(std::isfinite(resolution_m) && resolution_m > 0,
          "GlobalRegistrationConfigForResolution: resolution must be positive");
  GlobalRegistrationConfig c;
  c.voxel_m = resolution_m;
  c.normals.radius_m = 2.5 * resolution_m;
  c.keypoints.uniform.voxel_size_m = 2.5 * resolution_m;
  c.shot.support_radius_m = 12.0 * resolution_m;
  c.ransac.inlier_threshold_m = 2.0 * resolution_m;
  c.ransac.max_iterations = 30000;
  c.icp.max_correspondence_distance_m = 5.0 * resolution_m;
  c.icp.final_correspondence_distance_m = resolution_m;
  return c;
}

}  // namespace voxfuse::recognition
