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
