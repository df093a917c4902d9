#include <voxfuse/fusion/dem_from_volume.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>
#include <voxfuse/fusion/elevation_integration.hpp>

#include <algorithm>
#include <cmath>
#include <tuple>
#include <vector>


namespace voxfuse {
namespace {

struct Crossing {
  std::int32_t i, j;
  double z_m;
};

}  // namespace

ElevationMap DemFromVolume(const Volume& volume, const DemFromVolumeConfig& config) {
  const double voxel = volume.voxel_size_m();
  const double cell = config.cell_size_m > 0.0 ? config.cell_size_m : voxel;
  Require(std::isfinite(cell) && config.cell_size_m >= 0.0, "DemFromVolume: cell_size_m must be >= 0 and finite");
  Require(config.min_weight >= 0.0f, "DemFromVolume: min_weight must be >= 0");
  ElevationMapConfig map_config;
  map_config.cell_size_m = cell;
  map_config.origin_world = config.origin_world.value_or(Eigen::Vector3d(-0.5 * voxel, -0.5 * voxel, 0.0));
  map_config.units = volume.config().units;
  ElevationMap map(map_config);

  using LeafT = Volume::Grid::TreeType::LeafNodeType;
  std::vector<const LeafT*> leaves;
  leaves.reserve(volume.tsdf().tree().leafCount());
  for (auto it = volume.tsdf().tree().cbeginLeaf(); it; ++it) leaves.push_back(&*it);
  std::vector<std::vector<Crossing>> per_leaf(leaves.size());
  const int threads = ThreadCount(config.num_threads);
  const auto n = static_cast<long long>(leaves.size());
#pragma omp parallel num_threads(threads)
  {
    auto tsdf = volume.tsdf().getConstAccessor();
    auto weight = volume.weight().getConstAccessor();
#pragma omp for schedule(dynamic, 16)
    for (long long l = 0; l < n; ++l) {
      std::vector<Crossing>& out = per_leaf[l];
      for (auto v = leaves[l]->cbeginValueOn(); v; ++v) {
        const float below = *v;
        if (below > 0.0f) continue;
        const openvdb::Coord c = v.getCoord();
        if (weight.getValue(c) < config.min_weight) continue;
        const openvdb::Coord up = c.offsetBy(0, 0, 1);
        float above = 0.0f;
        if (!tsdf.probeValue(up, above) || above <= 0.0f || weight.getValue(up) < config.min_weight) continue;
        const double t = static_cast<double>(below) / (static_cast<double>(below) - above);  // in [0, 1)
        out.push_back({c.x(), c.y(), (c.z() + t) * voxel});
      }
    }
  }
  std::vector<Crossing> all;
  for (const auto& v : per_leaf) all.insert(all.end(), v.begin(), v.end());
  // Highest crossing per column first; ties cannot reorder (total order on i, j, z).
  std::sort(all.begin(), all.end(), [](const Crossing& a, const Crossing& b) {
    return std::tie(a.i, a.j, b.z_m) < std::tie(b.i, b.j, a.z_m);
  });
  PointCloud columns;
  for (size_t q = 0; q < all.size(); ++q) {
    if (q > 0 && all[q].i == all[q - 1].i && all[q].j == all[q - 1].j) continue;
    columns.points.emplace_back(all[q].i * voxel, all[q].j * voxel, all[q].z_m);
  }
  CloudIntegrationConfig fuse;
  fuse.gate_mahalanobis = 0.0;  // columns of one cell are not repeated measurements of one height
  fuse.num_threads = config.num_threads;
  IntegrateCloud(map, columns, Pose::Identity(), 0.0, fuse);
  return map;
}

}  // namespace voxfuse
