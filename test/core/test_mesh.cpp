#include "analytic_volume.hpp"

#include <voxfuse/core/mesh.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>

namespace voxfuse {
namespace {

constexpr double kVoxel = 0.01;
constexpr double kRadius = 0.2;

Volume SphereVolume(const Eigen::AlignedBox3d& observed) {
  Volume volume(VolumeConfig{kVoxel, 3 * kVoxel, "m"});
  test::FillAnalytic(
      volume,
      [](const Eigen::Vector3d& p) {
        return test::SphereSdf(p, {0, 0, 0}, kRadius);
      },
      observed, 3 * kVoxel);
  return volume;
}

TEST(ExtractMesh, SphereVerticesLieOnTheSurfaceWithOutwardNormals) {
  const Volume volume =
      SphereVolume(Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-0.3), Eigen::Vector3d::Constant(0.3)));
  const TriangleMesh mesh = ExtractMesh(volume);
  ASSERT_GT(mesh.triangles.size(), 1000u);
  ASSERT_EQ(mesh.vertex_normals.size(), mesh.vertices.size());
  double sum = 0, worst = 0;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const double err = std::abs(mesh.vertices[i].norm() - kRadius);
    sum += err;
    worst = std::max(worst, err);
    EXPECT_GT(mesh.vertex_normals[i].dot(mesh.vertices[i].normalized()), 0.99);
  }
  // Linear interpolation along edges of a curved zero set errs by O(h^2 / R) = 0.05 voxel.
  EXPECT_LT(sum / mesh.vertices.size(), 0.1 * kVoxel);
  EXPECT_LT(worst, 0.5 * kVoxel);
  // Triangles wind so their geometric normal points out of the solid (positive side).
  int outward = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d n =
        (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    outward += n.dot(mesh.vertices[t[0]]) > 0;
  }
  EXPECT_GT(outward, 0.99 * mesh.triangles.size());
}

TEST(ExtractMesh, CoversTheWholeSphere) {
  const Volume volume =
      SphereVolume(Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-0.3), Eigen::Vector3d::Constant(0.3)));
  const TriangleMesh mesh = ExtractMesh(volume);
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d p = kRadius * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    double best = 1e9;
    for (const auto& v : mesh.vertices) best = std::min(best, (v - p).squaredNorm());
    EXPECT_LT(std::sqrt(best), kVoxel) << "a surface point has no mesh vertex within one voxel";
  }
}

TEST(ExtractMesh, ClosedSurfaceIsWatertightAndThreadCountFree) {
  const Volume volume =
      SphereVolume(Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-0.3), Eigen::Vector3d::Constant(0.3)));
  const TriangleMesh mesh = ExtractMesh(volume);
  // Fully observed closed surface: every edge is shared by exactly two triangles, once in each direction
  // (consistent winding), and no triangle is degenerate in its indices.
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : mesh.triangles) {
    ASSERT_TRUE(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
    for (int j = 0; j < 3; ++j) ++directed[{t[j], t[(j + 1) % 3]}];
  }
  for (const auto& [edge, count] : directed) {
    ASSERT_EQ(count, 1) << "edge " << edge.first << "-" << edge.second << " used twice in one direction";
    ASSERT_EQ(directed.count({edge.second, edge.first}), 1u) << "boundary edge on a closed surface";
  }
  // Euler characteristic of a sphere: V - E + F = 2.
  const long long v = static_cast<long long>(mesh.vertices.size());
  const long long e = static_cast<long long>(directed.size()) / 2;
  const long long f = static_cast<long long>(mesh.triangles.size());
  EXPECT_EQ(v - e + f, 2);

  MeshConfig one;
  one.num_threads = 1;
  const TriangleMesh single = ExtractMesh(volume, one);
  ASSERT_EQ(single.vertices.size(), mesh.vertices.size());
  ASSERT_EQ(single.triangles.size(), mesh.triangles.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) ASSERT_EQ(single.vertices[i], mesh.vertices[i]);
  for (size_t i = 0; i < mesh.triangles.size(); ++i) ASSERT_EQ(single.triangles[i], mesh.triangles[i]);
}

TEST(ExtractMesh, NoSurfaceWhereNothingWasObserved) {
  // Observe only the upper half: the mesh must stop at the observed boundary, not close the sphere.
  const Volume volume =
      SphereVolume(Eigen::AlignedBox3d(Eigen::Vector3d(-0.3, -0.3, 0.0), Eigen::Vector3d(0.3, 0.3, 0.3)));
  const TriangleMesh mesh = ExtractMesh(volume);
  ASSERT_FALSE(mesh.vertices.empty());
  for (const auto& v : mesh.vertices) {
    EXPECT_GT(v.z(), -kVoxel);
    EXPECT_NEAR(v.norm(), kRadius, 0.5 * kVoxel);
  }
}

TEST(ExtractMesh, SeamsBetweenFrontAndBackBandsAreNotSurfaces) {
  // An occlusion boundary: free space (+truncation) meets the back of another band (-0.9 truncation) with no
  // band in between (y < 6), and beside it, apart, a true surface (a plane, 1 voxel per voxel; y >= 10).
  Volume volume(VolumeConfig{kVoxel, 3 * kVoxel, "m"});
  const float trunc = static_cast<float>(volume.truncation_m());
  for (int x = 0; x < 16; ++x)
    for (int y = 0; y < 16; ++y)
      for (int z = 0; z < 16; ++z) {
        if (y >= 6 && y < 10) continue;                            // unobserved gap: no cube spans both regions
        const float sdf = y < 6 ? (x < 8 ? trunc : -0.9f * trunc)  // seam at x = 7.5
                                : std::clamp((z - 7.5f) * static_cast<float>(kVoxel), -trunc, trunc);  // plane
        volume.SetVoxel(openvdb::Coord(x, y, z), sdf, 1.0f);
      }
  const TriangleMesh mesh = ExtractMesh(volume);
  ASSERT_FALSE(mesh.triangles.empty());
  for (const auto& v : mesh.vertices) {
    EXPECT_NEAR(v.z(), 7.5 * kVoxel, 1e-6);  // on the plane ...
    EXPECT_GE(v.y(), 10.0 * kVoxel);         // ... and not on the seam
  }
  // With the seam rule relaxed past the jump (1.9 truncations), the seam is meshed as a wall at x = 7.5.
  MeshConfig loose;
  loose.max_jump_truncations = 2.0f;
  const TriangleMesh walls = ExtractMesh(volume, loose);
  EXPECT_GT(walls.triangles.size(), mesh.triangles.size());
}

TEST(ExtractSurfacePoints, PointsOnSphereWithGradientNormals) {
  const Volume volume =
      SphereVolume(Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-0.3), Eigen::Vector3d::Constant(0.3)));
  const PointCloud cloud = ExtractSurfacePoints(volume);
  ASSERT_TRUE(cloud.HasNormals());
  // Three axes of crossings over a sphere of area 4 pi R^2 = 0.5 m^2 at 1 cm: ~ 1.5 * area / h^2.
  EXPECT_GT(cloud.size(), 5000u);
  for (size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_NEAR(cloud.points[i].norm(), kRadius, 0.1 * kVoxel);
    EXPECT_GT(cloud.normals[i].dot(cloud.points[i].normalized()), 0.99);
  }
  // Same input, any thread count: same points in the same order.
  const PointCloud single = ExtractSurfacePoints(volume, SurfacePointsConfig{0.0f, 1});
  ASSERT_EQ(single.size(), cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) EXPECT_EQ(single.points[i], cloud.points[i]);
}

}  // namespace
}  // namespace voxfuse
