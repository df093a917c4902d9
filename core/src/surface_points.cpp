#include <voxfuse/core/error.hpp>
#include <voxfuse/core/mesh.hpp>
#include <voxfuse/core/parallel.hpp>

#include <cmath>

namespace voxfuse {

std::vector<ZeroCrossing> FindZeroCrossings(const Volume& volume, const ZeroCrossingConfig& config) {
  Require(std::isfinite(config.min_weight) && config.min_weight >= 0.0f,
          "FindZeroCrossings: min_weight must be finite and >= 0");
  Require(config.max_jump_voxels > 0.0f, "FindZeroCrossings: max_jump_voxels must be positive");
  std::vector<const Volume::Leaf*> leaves;
  leaves.reserve(volume.LeafCount());
  for (auto leaf = volume.grid().tree().cbeginLeaf(); leaf; ++leaf) leaves.push_back(leaf.getLeaf());

  const VoxelCodec codec = volume.codec();
  const float max_jump = config.max_jump_voxels * static_cast<float>(volume.voxel_size_m());
  const float min_weight = std::max(config.min_weight, 1e-12f);
  std::vector<std::vector<ZeroCrossing>> per_leaf(leaves.size());
  const int threads = ThreadCount(config.num_threads);
#pragma omp parallel num_threads(threads)
  {
    auto acc = volume.grid().getConstAccessor();
#pragma omp for schedule(dynamic, 16)
    for (long long li = 0; li < static_cast<long long>(leaves.size()); ++li) {
      std::vector<ZeroCrossing>& out = per_leaf[static_cast<size_t>(li)];
      for (auto voxel = leaves[static_cast<size_t>(li)]->cbeginValueOn(); voxel; ++voxel) {
        if (VoxelCodec::Weight(*voxel) < min_weight) continue;
        const float a = codec.Sdf(*voxel);
        const openvdb::Coord ijk = voxel.getCoord();
        for (int axis = 0; axis < 3; ++axis) {
          if (!(config.axes & (1u << axis))) continue;
          openvdb::Coord next = ijk;
          next[axis] += 1;
          std::int32_t packed;
          if (!acc.probeValue(next, packed) || VoxelCodec::Weight(packed) < min_weight) continue;
          const float b = codec.Sdf(packed);
          if ((a >= 0.0f) == (b >= 0.0f) || std::abs(a - b) > max_jump) continue;
          out.push_back({ijk, axis, a / (a - b), a < 0.0f});
        }
      }
    }
  }
  size_t total = 0;
  for (const auto& c : per_leaf) total += c.size();
  std::vector<ZeroCrossing> all;
  all.reserve(total);
  for (const auto& c : per_leaf) all.insert(all.end(), c.begin(), c.end());
  return all;
}

PointCloud ExtractSurfacePoints(const Volume& volume, const SurfacePointsConfig& config) {
  ZeroCrossingConfig zc;
  zc.min_weight = config.min_weight;
  zc.num_threads = config.num_threads;
  const std::vector<ZeroCrossing> crossings = FindZeroCrossings(volume, zc);
  const double voxel = volume.voxel_size_m();
  const long long n = static_cast<long long>(crossings.size());
  std::vector<Eigen::Vector3d> points(crossings.size()), normals(crossings.size());
  std::vector<char> ok(crossings.size(), 0);
#pragma omp parallel num_threads(ThreadCount(config.num_threads))
  {
    SdfSampler sampler(volume);
#pragma omp for schedule(static)
    for (long long i = 0; i < n; ++i) {
      const ZeroCrossing& c = crossings[static_cast<size_t>(i)];
      Eigen::Vector3d p(c.voxel.x(), c.voxel.y(), c.voxel.z());
      p[c.axis] += c.t;
      p *= voxel;
      const auto s = sampler.Sample(p, config.min_weight);
      if (!s || s->gradient.norm() < 1e-6f) continue;
      points[static_cast<size_t>(i)] = p;
      normals[static_cast<size_t>(i)] = s->gradient.cast<double>().normalized();
      ok[static_cast<size_t>(i)] = 1;
    }
  }
  PointCloud cloud;
  for (size_t i = 0; i < crossings.size(); ++i) {
    if (!ok[i]) continue;
    cloud.points.push_back(points[i]);
    cloud.normals.push_back(normals[i]);
  }
  return cloud;
}

}  // namespace voxfuse
