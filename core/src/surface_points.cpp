#include <voxfuse/core/mesh.hpp>

#include <voxfuse/core/parallel.hpp>

#include <cmath>

namespace voxfuse {

PointCloud ExtractSurfacePoints(const Volume& volume, const SurfacePointsConfig& config) {
  std::vector<const Volume::Grid::TreeType::LeafNodeType*> leaves;
  leaves.reserve(volume.LeafCount());
  for (auto leaf = volume.tsdf().tree().cbeginLeaf(); leaf; ++leaf) leaves.push_back(leaf.getLeaf());

  const double voxel = volume.voxel_size_m();
  // A true crossing changes the SDF by at most about one voxel per voxel; bigger jumps are the seams
  // between the front and back truncation bands at occlusion boundaries.
  const float max_jump = static_cast<float>(2.0 * voxel);
  std::vector<PointCloud> per_leaf(leaves.size());
  const int threads = ThreadCount(config.num_threads);

#pragma omp parallel num_threads(threads)
  {
    SdfSampler sampler(volume);
    auto tsdf = volume.tsdf().getConstAccessor();
    auto weight = volume.weight().getConstAccessor();
#pragma omp for schedule(dynamic, 16)
    for (int li = 0; li < static_cast<int>(leaves.size()); ++li) {
      PointCloud& out = per_leaf[li];
      for (auto voxel_it = leaves[li]->cbeginValueOn(); voxel_it; ++voxel_it) {
        const openvdb::Coord ijk = voxel_it.getCoord();
        const float a = *voxel_it;
        if (weight.getValue(ijk) < std::max(config.min_weight, 1e-12f)) continue;
        for (int axis = 0; axis < 3; ++axis) {
          openvdb::Coord next = ijk;
          next[axis] += 1;
          float b;
          if (!tsdf.probeValue(next, b)) continue;
          if ((a >= 0.0f) == (b >= 0.0f) || std::abs(a - b) > max_jump) continue;
          if (weight.getValue(next) < std::max(config.min_weight, 1e-12f)) continue;
          const double t = a / (a - b);
          Eigen::Vector3d p(ijk.x(), ijk.y(), ijk.z());
          p[axis] += t;
          p *= voxel;
          auto s = sampler.Sample(p, config.min_weight);
          if (!s || s->gradient.norm() < 1e-6f) continue;
          out.points.push_back(p);
          out.normals.push_back(s->gradient.cast<double>().normalized());
        }
      }
    }
  }

  PointCloud cloud;
  size_t total = 0;
  for (const auto& c : per_leaf) total += c.size();
  cloud.points.reserve(total);
  cloud.normals.reserve(total);
  for (const auto& c : per_leaf) {
    cloud.points.insert(cloud.points.end(), c.points.begin(), c.points.end());
    cloud.normals.insert(cloud.normals.end(), c.normals.begin(), c.normals.end());
  }
  return cloud;
}

}  // namespace voxfuse
