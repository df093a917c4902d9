// Ground-truth checks shared by the fusion tests: mesh accuracy and surface coverage against a sim scene.
#pragma once

#include <voxfuse/core/mesh.hpp>
#include <voxfuse/core/volume.hpp>
#include <voxfuse/sim/scene.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace voxfuse::test {

/// A lidar upright (identity rotation) at four interior viewpoints of the room (every other RoomViewpoints(8)).
inline std::vector<Pose> RoomLidarPoses() {
  std::vector<Pose> poses;
  const auto views = sim::RoomViewpoints(8);
  for (size_t i = 0; i < views.size(); i += 2) {
    Pose T = Pose::Identity();
    T.translation() = views[i].translation();
    poses.push_back(T);
  }
  return poses;
}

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

/// Distance from p to the triangle (a, b, c): closest point by Voronoi regions (Ericson, RTCD 5.1.5).
inline double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return ap.norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return bp.norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return cp.norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0)
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

/// Fraction of samples within max_dist_m of the mesh (the issue's coverage definition: "lie within one voxel
/// of the mesh"), by exact point-to-triangle distance over a hash grid of cell max_dist_m.
inline double MeshCoveredFraction(const TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& samples,
                                  double max_dist_m) {
  if (samples.empty()) return NAN;
  const double inv = 1.0 / max_dist_m;
  auto key = [](long long x, long long y, long long z) {
    return static_cast<std::uint64_t>((x & 0x1fffff) | ((y & 0x1fffff) << 21) | ((z & 0x1fffff) << 42));
  };
  std::unordered_map<std::uint64_t, std::vector<int>> cells;
  for (int t = 0; t < static_cast<int>(mesh.triangles.size()); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    Eigen::Vector3d lo = mesh.vertices[tri[0]], hi = lo;
    for (int k = 1; k < 3; ++k) lo = lo.cwiseMin(mesh.vertices[tri[k]]), hi = hi.cwiseMax(mesh.vertices[tri[k]]);
    const Eigen::Array3d l = (lo * inv).array().floor(), h = (hi * inv).array().floor();
    for (long long x = static_cast<long long>(l.x()); x <= static_cast<long long>(h.x()); ++x)
      for (long long y = static_cast<long long>(l.y()); y <= static_cast<long long>(h.y()); ++y)
        for (long long z = static_cast<long long>(l.z()); z <= static_cast<long long>(h.z()); ++z)
          cells[key(x, y, z)].push_back(t);
  }
  size_t covered = 0;
  for (const auto& p : samples) {
    const Eigen::Array3d c = (p * inv).array().floor();
    bool hit = false;
    // A triangle within max_dist of p overlaps the cube p +- max_dist, hence one of the 27 cells around p's.
    for (int dx = -1; dx <= 1 && !hit; ++dx)
      for (int dy = -1; dy <= 1 && !hit; ++dy)
        for (int dz = -1; dz <= 1 && !hit; ++dz) {
          const auto it = cells.find(key(static_cast<long long>(c.x()) + dx, static_cast<long long>(c.y()) + dy,
                                         static_cast<long long>(c.z()) + dz));
          if (it == cells.end()) continue;
          for (int t : it->second) {
            const Eigen::Vector3i& tri = mesh.triangles[t];
            if (PointTriangleDistance(p, mesh.vertices[tri[0]], mesh.vertices[tri[1]], mesh.vertices[tri[2]]) <=
                max_dist_m) {
              hit = true;
              break;
            }
          }
        }
    covered += hit ? 1 : 0;
  }
  return static_cast<double>(covered) / static_cast<double>(samples.size());
}

/// Keeps the samples some camera sees unoccluded, at an incidence angle below `max_incidence_deg` (between the
/// viewing ray and the surface normal from the scene's SDF gradient), projecting at least two voxels inside
/// the image border, and with a return (depth <= max_range_m) at every pixel within sqrt(3) voxels of it.
/// That is the region a projective TSDF observes: the trilinear stencil of a sample spans the 8 voxels within
/// sqrt(3) voxels of it, and a stencil voxel that projects off the image or onto a no-return pixel (past the
/// silhouette of a part against empty background) lies in no camera's measured region, so nothing can
/// observe it; voxels just behind a surface seen only at grazing angles lie more than the truncation
/// distance behind it along the ray.
inline std::vector<Eigen::Vector3d> WellObserved(const sim::Scene& scene, const std::vector<Eigen::Vector3d>& samples,
                                                 const PinholeCamera& camera, const std::vector<Pose>& T_world_cameras,
                                                 double max_incidence_deg, double voxel_m,
                                                 double max_range_m = INFINITY) {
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
      // Returns on a ring of radius sqrt(3) voxels around the projection (8 directions).
      const double r_px = std::sqrt(3.0) * voxel_m * camera.fx / p_c.z();
      bool all_return = true;
      for (int a = 0; a < 8 && all_return; ++a) {
        const double u = uv.x() + r_px * std::cos(a * M_PI / 4.0), v = uv.y() + r_px * std::sin(a * M_PI / 4.0);
        const Eigen::Vector3d ray_c = camera.RayDirection(u, v);  // z = 1
        const Eigen::Vector3d dir = T.linear() * ray_c.normalized();
        const double hit = scene.Intersect(T.translation(), dir, max_range_m * ray_c.norm());
        all_return = hit > 0.0;
      }
      if (!all_return) continue;
      kept.push_back(p);
      break;
    }
  }
  return kept;
}

/// True when both volumes hold exactly the same active voxels with bit-identical packed values.
inline bool SameGrids(const Volume& a, const Volume& b) {
  if (a.ActiveVoxelCount() != b.ActiveVoxelCount() || a.LeafCount() != b.LeafCount()) return false;
  auto acc = b.grid().getConstAccessor();
  for (auto it = a.grid().cbeginValueOn(); it; ++it) {
    std::int32_t v = 0;
    if (!acc.probeValue(it.getCoord(), v) || v != *it) return false;
  }
  return true;
}

}  // namespace voxfuse::test
