#include <voxfuse/fusion/integrate_scan.hpp>

#include <voxfuse/core/error.hpp>

#include <cmath>
#include <string>

#include "common.hpp"
#include "range_image.hpp"
#include "range_image_fuse.hpp"

namespace voxfuse {

IntegrationStats IntegrateScan(Volume& volume, const PointCloud& points_sensor, const Pose& T_world_sensor,
                               const ScanIntegrationConfig& config) {
  const std::string fn = "IntegrateScan";
  fusion_detail::ValidateCommon(fn, volume, T_world_sensor, config.min_range_m, config.max_range_m,
                                config.max_weight, config.num_threads, "range");
  Require(points_sensor.size() < (1ull << 31), fn + ": too many points in one scan");
  Require(std::isfinite(config.azimuth_resolution_deg) && config.azimuth_resolution_deg >= 0.0 &&
              config.azimuth_resolution_deg <= 90.0,
          fn + ": azimuth_resolution_deg must be in [0, 90] (0 = estimate), got " +
              std::to_string(config.azimuth_resolution_deg));
  Require(config.beam_elevations_deg.size() < 32768, fn + ": more than 32767 beam elevations");
  std::vector<double> beams_rad;
  for (double e : config.beam_elevations_deg) {
    Require(std::isfinite(e) && e > -90.0 && e < 90.0,
            fn + ": beam_elevations_deg must lie in (-90, 90), got " + std::to_string(e));
    beams_rad.push_back(e * M_PI / 180.0);
  }
  const bool color = config.integrate_color && points_sensor.colors.size() == points_sensor.size();
  Require(!config.integrate_color || color,
          fn + ": integrate_color needs one colour per point, got " + std::to_string(points_sensor.colors.size()) +
              " for " + std::to_string(points_sensor.size()) + " points");

  const int threads = fusion_detail::ThreadCount(config.num_threads);
  const long long n = static_cast<long long>(points_sensor.size());
  std::vector<std::uint8_t> valid(points_sensor.size(), 0);
  size_t count = 0;
  double far = 0.0;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(+ : count) reduction(max : far)
  for (long long i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = points_sensor.points[static_cast<size_t>(i)];
    if (!p.allFinite()) continue;
    const double r = p.norm();
    if (!(r >= config.min_range_m && r <= config.max_range_m)) continue;
    valid[static_cast<size_t>(i)] = 1, ++count, far = std::max(far, r);
  }
  IntegrationStats stats;
  stats.points = count;
  if (count == 0) return stats;
  fusion_detail::RequireReachInRange(fn, volume, T_world_sensor,
                                     far + volume.truncation_m() + 2.0 * fusion_detail::kLeafDim * volume.voxel_size_m());
  // Read-only up to here: a thrown error leaves the volume untouched.
  fusion_detail::SphericalImage image =
      fusion_detail::BinScan(points_sensor.points, valid, beams_rad, config.azimuth_resolution_deg * M_PI / 180.0,
                             color ? &points_sensor.colors : nullptr, threads);
  const IntegrationStats fused = fusion_detail::FuseSpherical(volume, image, T_world_sensor, fusion_detail::FuseParamsOf(config));
  stats.voxel_updates = fused.voxel_updates;
  stats.leaves_touched = fused.leaves_touched;
  return stats;
}

}  // namespace voxfuse
