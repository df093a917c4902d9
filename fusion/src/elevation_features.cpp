#include <voxfuse/fusion/elevation_features.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace voxfuse {
namespace {

void Validate(const TraversabilityConfig& c) {
  Require(c.window_radius_m > 0 && c.critical_slope_deg > 0 && c.critical_step_m > 0 && c.critical_roughness_m > 0,
          "TraversabilityConfig: window radius and critical values must be positive");
  Require(c.min_cells >= 3, "TraversabilityConfig.min_cells must be >= 3 (a plane needs three cells)");
  Require(c.slope_weight >= 0 && c.step_weight >= 0 && c.roughness_weight >= 0,
          "TraversabilityConfig: weights must be >= 0");
}

double Mean(const ElevationCell* cell) { return cell && cell->count > 0 ? cell->mean_m : NAN; }

}  // namespace

TerrainFeatures TerrainFeaturesAt(const ElevationMap& map, const CellKey& key, const TraversabilityConfig& config) {
  Validate(config);
  TerrainFeatures f;
  const double h0 = Mean(map.Find(key));
  if (std::isnan(h0)) return f;
  const double c = map.cell_size_m();
  const int radius = std::max(1, static_cast<int>(std::floor(config.window_radius_m / c)));
  const double r2 = std::max(config.window_radius_m * config.window_radius_m, c * c);
  // Normal equations of z = a x + b y + h, in metres relative to the centre cell (well conditioned).
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  double sum_zz = 0.0, step = 0.0;
  int used = 0;
  for (int di = -radius; di <= radius; ++di) {
    for (int dj = -radius; dj <= radius; ++dj) {
      const double x = di * c, y = dj * c;
      if (x * x + y * y > r2 + 1e-9) continue;
      const double h = Mean(map.Find({key.i + di, key.j + dj}));
      if (std::isnan(h)) continue;
      const double z = h - h0;
      if (std::abs(di) <= 1 && std::abs(dj) <= 1) step = std::max(step, std::abs(z));
      const Eigen::Vector3d u(x, y, 1.0);
      A += u * u.transpose();
      rhs += u * z;
      sum_zz += z * z;
      ++used;
    }
  }
  f.step_m = static_cast<float>(step);
  if (used < config.min_cells) return f;
  const Eigen::Vector3d abc = A.ldlt().solve(rhs);
  if (!abc.allFinite()) return f;
  // Residual sum of squares of the least-squares fit: z'z - p' A p (p solves A p = rhs).
  const double rss = std::max(0.0, sum_zz - abc.dot(rhs));
  f.slope_rad = static_cast<float>(std::atan(std::hypot(abc.x(), abc.y())));
  f.roughness_m = static_cast<float>(std::sqrt(rss / used));
  f.valid = true;
  const double slope_ratio = f.slope_rad / (config.critical_slope_deg * M_PI / 180.0);
  const double step_ratio = f.step_m / config.critical_step_m;
  const double rough_ratio = f.roughness_m / config.critical_roughness_m;
  if (slope_ratio >= 1.0 || step_ratio >= 1.0 || rough_ratio >= 1.0) {
    f.traversability = 0.0f;
  } else {
    const double wsum = config.slope_weight + config.step_weight + config.roughness_weight;
    const double penalty = wsum > 0 ? (config.slope_weight * slope_ratio + config.step_weight * step_ratio +
                                       config.roughness_weight * rough_ratio) /
                                          wsum
                                    : 0.0;
    f.traversability = static_cast<float>(std::clamp(1.0 - penalty, 0.0, 1.0));
  }
  return f;
}

std::vector<TerrainFeatures> ComputeTerrainFeatures(const ElevationMap& map, const TraversabilityConfig& config) {
  Validate(config);
  std::vector<TerrainFeatures> out(map.size());
  const auto n = static_cast<long long>(map.size());
  const int threads = config.num_threads > 0 ? config.num_threads : 0;
#pragma omp parallel for schedule(dynamic, 512) num_threads(ThreadCount(threads))
  for (long long q = 0; q < n; ++q) out[q] = TerrainFeaturesAt(map, map.keys()[q], config);
  return out;
}

}  // namespace voxfuse
