// Ground-truth checks shared by the fusion tests: mesh accuracy and surface coverage against a sim scene.
#pragma once

#include <voxfuse/core/mesh.hpp>
#include <voxfuse/core/volume.hpp>
#include <voxfuse/sim/scene.hpp>

#include <cmath>
#include <vector>

namespace voxfuse::test {

/// Mean |true signed distance| of the mesh vertices, in voxels (NaN for an empty mesh).
inline double MeanVertexErrorVox(const TriangleMesh& mesh, const sim::Scene& scene, double voxel_m) {
  if (mesh.vertices.empty()) return NAN;
  double sum = 0.0;
  for (const auto& v : mesh.vertices) sum += std::abs(scene.SignedDistance(v));
  return sum / static_cast<double>(mesh.vertices.size()) / voxel_m;
}

/// Fraction of true-surface samples where the fused TSDF is observed and |fused sdf| <= 1 voxel, i.e. the
/// fused zero level set passes within one voxel of the sample.
inline double CoveredFraction(const Volume& volume, const std::vector<Eigen::Vector3d>& samples) {
  if (samples.empty()) return NAN;
  SdfSampler sampler(volume);
  size_t covered = 0;
  for (const auto& p : samples) {
    const auto s = sampler.Sample(p);
    if (s && std::abs(s->sdf_m) <= volume.voxel_size_m()) ++covered;
  }
  return static_cast<double>(covered) / static_cast<double>(samples.size());
}

/// Keeps the samples some camera sees unoccluded, at an incidence angle below `max_incidence_deg` (between the
/// viewing ray and the surface normal from the scene's SDF gradient), and projecting at least two voxels inside
/// the image border. That is the region a projective TSDF observes: the voxels around a sample on the very edge
/// of the image lie outside every frustum, and voxels just behind a surface seen only at grazing angles lie
/// more than the truncation distance behind it along the ray.
inline std::vector<Eigen::Vector3d> WellObserved(const sim::Scene& scene, const std::vector<Eigen::Vector3d>& samples,
                                                 const PinholeCamera& camera, const std::vector<Pose>& T_world_cameras,
                                                 double max_incidence_deg, double voxel_m) {
  const double min_cos = std::cos(max_incidence_deg * M_PI / 180.0), h = 1e-4;
  std::vector<Eigen::Vector3d> kept;
  for (const auto& p : samples) {
    Eigen::Vector3d n;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[k] = h;
      n[k] = scene.SignedDistance(p + e) - scene.SignedDistance(p - e);
    }
    if (n.norm() == 0.0) continue;
    n.normalize();
    for (const Pose& T : T_world_cameras) {
      const Eigen::Vector3d p_c = T.inverse() * p;
      if (p_c.z() <= 0.0) continue;
      const Eigen::Vector2d uv = camera.Project(p_c);
      const double margin = 2.0 * voxel_m * camera.fx / p_c.z() + 1.0;
      if (uv.x() < margin || uv.y() < margin || uv.x() > camera.width - 1 - margin ||
          uv.y() > camera.height - 1 - margin)
        continue;
      const Eigen::Vector3d to_cam = T.translation() - p;
      const double dist = to_cam.norm();
      if (n.dot(to_cam / dist) < min_cos) continue;
      const double t = scene.Intersect(T.translation(), -to_cam / dist, dist + 1.0);
      if (t > 0.0 && t < dist - 1e-3) continue;  // occluded from this camera
      kept.push_back(p);
      break;
    }
  }
  return kept;
}

/// True when both grids hold exactly the same active voxels with bit-identical values.
inline bool SameGrids(const Volume& a, const Volume& b) {
  if (a.ActiveVoxelCount() != b.ActiveVoxelCount() || a.LeafCount() != b.LeafCount()) return false;
  auto ta = b.tsdf().getConstAccessor();
  auto wa = b.weight().getConstAccessor();
  for (auto it = a.tsdf().cbeginValueOn(); it; ++it) {
    float v = 0.0f;
    if (!ta.probeValue(it.getCoord(), v) || v != *it) return false;
  }
  for (auto it = a.weight().cbeginValueOn(); it; ++it) {
    float v = 0.0f;
    if (!wa.probeValue(it.getCoord(), v) || v != *it) return false;
  }
  return true;
}

}  // namespace voxfuse::test
