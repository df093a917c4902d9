// Shared by the detection tests and the accuracy table: a seeded engine scene fused into a TSDF volume from
// the simulator's viewpoint grid, plus the oil-filter triplet model and the pose error against the truth.
#pragma once

#include <voxfuse/core/mesh.hpp>
#include <voxfuse/core/volume.hpp>
#include <voxfuse/fusion/integrate_depth.hpp>
#include <voxfuse/recognition/detect.hpp>
#include <voxfuse/recognition/part_model.hpp>
#include <voxfuse/sim/part_scan.hpp>
#include <voxfuse/sim/scene.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

namespace voxfuse::test {

struct EngineCase {
  Pose T_world_part;               ///< ground truth of the filter triplet
  std::unique_ptr<Volume> volume;  ///< fused map of the engine underside
};

/// Fuses the engine of `seed` from a rows x cols grid (Kinect-like noise, seeded) at `voxel_m`.
inline EngineCase FuseEngine(std::uint32_t seed, double voxel_m, int rows = 3, int cols = 3, int threads = 0) {
  const sim::Scene scene = sim::MakeEngineScene(seed);
  EngineCase c;
  c.T_world_part = scene.parts.at(0).T_world_part;
  VolumeConfig vc;
  vc.voxel_size_m = voxel_m;
  vc.truncation_m = 4.0 * voxel_m;
  c.volume = std::make_unique<Volume>(vc);
  sim::DepthCameraConfig dc;
  dc.seed = seed;
  dc.num_threads = threads;
  DepthIntegrationConfig ic;
  ic.num_threads = threads;
  const auto views = sim::EngineViewpoints(rows, cols);
  for (size_t i = 0; i < views.size(); ++i) {
    const DepthImage depth = sim::RenderDepth(scene, dc, views[i], static_cast<std::uint32_t>(i));
    IntegrateDepth(*c.volume, depth, dc.camera, views[i], ic);
  }
  return c;
}

/// Directions (part to camera) that see the triplet the way the engine's viewpoint grid does: from below and
/// around, never from above (the plate's top face and the filters' upper ends are hidden under the block).
inline std::vector<Eigen::Vector3d> TripletViewDirections() { return sim::ViewDirectionsFromBelow(); }

/// Directions within a cone of `half_angle_deg` about straight down (-z): the engine grid's cameras (z = -0.35 m,
/// 0.25 m apart, 0.55-0.8 m below the part) see the triplet within ~30 deg of -z.
inline std::vector<Eigen::Vector3d> TripletConeDirections(double half_angle_deg) {
  std::vector<Eigen::Vector3d> dirs{{0.0, 0.0, -1.0}};
  const double t = std::tan(half_angle_deg * M_PI / 180.0);
  for (int a = 0; a < 8; ++a) dirs.emplace_back(t * std::cos(a * M_PI / 4.0), t * std::sin(a * M_PI / 4.0), -1.0);
  return dirs;
}

/// The triplet model: an exact virtual scan of sim::MakeOilFilterTriplet from TripletViewDirections(), thinned
/// to one point per `voxel_m` cell. A full 14-direction scan also holds the plate's top face and the tops of
/// the filters, which the fused scene never sees (measured, uniform keypoints, match 0.5, seed 1: 14
/// directions put the best instance 0.99 m off; from below, 0.9 mm and 0.03 deg).
inline PointCloud TripletModel(double voxel_m, const std::vector<Eigen::Vector3d>& dirs = TripletViewDirections()) {
  sim::VirtualScanConfig vs;
  vs.camera.noise_sigma_at_1m_m = 0.0;
  vs.view_directions = dirs;
  return recognition::UniformSubsample(sim::VirtualScan(sim::MakeOilFilterTriplet(), vs), voxel_m);
}

/// The triplet model built the way the scene is: the part alone, rendered (Kinect-like noise) from
/// `views` directions below and around it, fused at `voxel_m` and turned into surface points. Same density
/// and SDF-gradient normals as the scene's surface points, so the SHOT descriptors agree far better than
/// with an exact scan.
inline PointCloud TripletModelFused(double voxel_m, int threads = 0) {
  const sim::Scene part = sim::MakeOilFilterTriplet();
  const std::vector<Eigen::Vector3d> dirs = TripletViewDirections();
  VolumeConfig vc;
  vc.voxel_size_m = voxel_m;
  vc.truncation_m = 4.0 * voxel_m;
  Volume volume(vc);
  sim::DepthCameraConfig dc;
  dc.num_threads = threads;
  DepthIntegrationConfig ic;
  ic.num_threads = threads;
  const auto cams = sim::ViewpointsAround(part.Bounds(), 0.6, dirs);
  for (size_t i = 0; i < cams.size(); ++i)
    IntegrateDepth(volume, sim::RenderDepth(part, dc, cams[i], static_cast<std::uint32_t>(i)), dc.camera, cams[i], ic);
  SurfacePointsConfig sp;
  sp.min_weight = 1.0f;
  sp.num_threads = threads;
  return ExtractSurfacePoints(volume, sp);
}

/// Detection settings for the engine with the given keypoint detector.
inline recognition::DetectConfig EngineDetectConfig(recognition::KeypointMethod method, double voxel_m) {
  auto c = recognition::DetectConfigForResolution(voxel_m, method);
  // Fused 5 mm TSDF surface vs exact scan: PCL's 0.25 keeps too few true matches for a 5-member consistency
  // group (measured, uniform, seed 1: 89 matches, 0 groups); 0.6 finds the triplet on seeds 1 and 2.
  c.match.max_squared_distance = 0.6f;
  return c;
}

struct PoseError {
  double translation_m;
  double rotation_deg;
};

inline PoseError ErrorOf(const Pose& estimate, const Pose& truth) {
  return {(estimate.translation() - truth.translation()).norm(), recognition::RotationDistanceDeg(estimate, truth)};
}

}  // namespace voxfuse::test
