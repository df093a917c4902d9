#include <voxfuse/recognition/part_model.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/recognition/keypoints.hpp>

#include <algorithm>
#include <cmath>
#include <random>

namespace voxfuse::recognition {

PointCloud SampleMeshSurface(const TriangleMesh& mesh, const MeshSamplingConfig& config) {
  Require(config.spacing_m > 0.0, "SampleMeshSurface: spacing_m must be positive");
  const int nv = static_cast<int>(mesh.vertices.size());
  const bool vertex_normals = mesh.vertex_normals.size() == mesh.vertices.size();
  std::vector<double> cumulative;
  std::vector<size_t> tri_index;
  double area = 0.0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& f = mesh.triangles[t];
    Require(f.minCoeff() >= 0 && f.maxCoeff() < nv, "SampleMeshSurface: triangle vertex index out of range");
    const double a =
        0.5 * (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]).norm();
    if (!(a > 0.0) || !std::isfinite(a)) continue;
    area += a;
    cumulative.push_back(area);
    tri_index.push_back(t);
  }
  Require(area > 0.0, "SampleMeshSurface: the mesh has no triangle with positive area");
  const size_t count = std::min(config.max_points,
                                std::max<size_t>(1, static_cast<size_t>(area / (config.spacing_m * config.spacing_m))));
  std::mt19937_64 rng(config.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  PointCloud cloud;
  cloud.points.reserve(count);
  cloud.normals.reserve(count);
  for (size_t i = 0; i < count; ++i) {
    const double pick = u01(rng) * area;
    const size_t k = std::min<size_t>(std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin(),
                                      cumulative.size() - 1);
    const Eigen::Vector3i& f = mesh.triangles[tri_index[k]];
    // Uniform point in a triangle: reflect (r1, r2) into the lower half of the unit square.
    double r1 = u01(rng), r2 = u01(rng);
    if (r1 + r2 > 1.0) r1 = 1.0 - r1, r2 = 1.0 - r2;
    const Eigen::Vector3d& a = mesh.vertices[f[0]];
    const Eigen::Vector3d& b = mesh.vertices[f[1]];
    const Eigen::Vector3d& c = mesh.vertices[f[2]];
    cloud.points.push_back(a + r1 * (b - a) + r2 * (c - a));
    Eigen::Vector3d n = vertex_normals ? ((1 - r1 - r2) * mesh.vertex_normals[f[0]] + r1 * mesh.vertex_normals[f[1]] +
                                          r2 * mesh.vertex_normals[f[2]])
                                       : (b - a).cross(c - a);
    if (n.norm() <= 0.0 || !n.allFinite()) n = (b - a).cross(c - a);
    cloud.normals.push_back(n.normalized());
  }
  return cloud;
}

PointCloud UniformSubsample(const PointCloud& cloud, double voxel_m) {
  Require(voxel_m >= 0.0 && std::isfinite(voxel_m), "UniformSubsample: voxel_m must be finite and >= 0");
  if (voxel_m == 0.0 || cloud.empty()) return cloud;
  UniformSamplingConfig config;
  config.voxel_size_m = voxel_m;
  PointCloud out;
  out.T_cloud_sensor = cloud.T_cloud_sensor;
  for (int i : UniformSampling(cloud, config)) {
    out.points.push_back(cloud.points[i]);
    if (cloud.HasNormals()) out.normals.push_back(cloud.normals[i]);
  }
  return out;
}

PointCloud ModelFromCloud(const PointCloud& cloud, const NormalEstimationConfig& normals) {
  PointCloud out;
  out.T_cloud_sensor = cloud.T_cloud_sensor;
  const bool has_normals = cloud.HasNormals();
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.points[i].allFinite() || (has_normals && !cloud.normals[i].allFinite())) continue;
    out.points.push_back(cloud.points[i]);
    if (has_normals) out.normals.push_back(cloud.normals[i]);
  }
  Require(!out.empty(), "ModelFromCloud: the cloud has no finite point");
  if (has_normals) return out;
  EstimateNormals(out, normals);
  PointCloud valid;
  valid.T_cloud_sensor = out.T_cloud_sensor;
  for (size_t i = 0; i < out.size(); ++i)
    if (out.normals[i].allFinite()) {
      valid.points.push_back(out.points[i]);
      valid.normals.push_back(out.normals[i]);
    }
  return valid;
}

}  // namespace voxfuse::recognition
