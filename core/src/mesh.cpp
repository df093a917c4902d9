#include <voxfuse/core/mesh.hpp>

#include <openvdb/tools/VolumeToMesh.h>

#include <omp.h>

namespace voxfuse {

TriangleMesh ExtractMesh(const Volume& volume, const MeshConfig& config) {
  TriangleMesh mesh;
  if (volume.empty()) return mesh;

  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*volume.SdfFloatGrid(), points, triangles, quads, /*isovalue=*/0.0, /*adaptivity=*/0.0);

  // A vertex is trusted when all 8 voxels around it are observed; the polygoniser also meets the
  // background (unobserved space) and would otherwise close surfaces there.
  const int n = static_cast<int>(points.size());
  std::vector<char> trusted(points.size(), 0);
  std::vector<Eigen::Vector3d> normals(points.size(), Eigen::Vector3d::Zero());
#pragma omp parallel
  {
    SdfSampler sampler(volume);
#pragma omp for schedule(static)
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d p(points[i].x(), points[i].y(), points[i].z());
      if (auto s = sampler.Sample(p, config.min_weight); s && s->gradient.norm() > 1e-6f) {
        trusted[i] = 1;
        normals[i] = s->gradient.cast<double>().normalized();
      }
    }
  }

  std::vector<int> remap(points.size(), -1);
  auto use_vertex = [&](unsigned idx) {
    if (remap[idx] < 0) {
      remap[idx] = static_cast<int>(mesh.vertices.size());
      mesh.vertices.emplace_back(points[idx].x(), points[idx].y(), points[idx].z());
      mesh.vertex_normals.push_back(normals[idx]);
    }
    return remap[idx];
  };
  // OpenVDB winds polygons facing the negative side; we flip them so that they face free space.
  auto add_triangle = [&](unsigned a, unsigned b, unsigned c) {
    if (!trusted[a] || !trusted[b] || !trusted[c]) return;
    mesh.triangles.emplace_back(use_vertex(a), use_vertex(c), use_vertex(b));
  };
  for (const auto& t : triangles) add_triangle(t[0], t[1], t[2]);
  for (const auto& q : quads) {
    add_triangle(q[0], q[1], q[2]);
    add_triangle(q[0], q[2], q[3]);
  }
  return mesh;
}

}  // namespace voxfuse
