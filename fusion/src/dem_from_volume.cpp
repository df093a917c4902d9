#include <voxfuse/fusion/dem_from_volume.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/mesh.hpp>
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

  // Upward-facing surfaces: negative below, non-negative above, along z.
  ZeroCrossingConfig zc;
  zc.axes = 0b100;
  zc.min_weight = config.min_weight;
  zc.num_threads = config.num_threads;
  std::vector<Crossing> all;
  for (const ZeroCrossing& c : FindZeroCrossings(volume, zc))
    if (c.rising) all.push_back({c.voxel.x(), c.voxel.y(), (c.voxel.z() + c.t) * voxel});
  // Highest crossing per column first; ties cannot reorder (total order on i, j, z).
  std::sort(all.begin(), all.end(),
            [](const Crossing& a, const Crossing& b) { return std::tie(a.i, a.j, b.z_m) < std::tie(b.i, b.j, a.z_m); });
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
