// Fusing point clouds into an ElevationMap: transform, rasterise, per-cell Kalman/Welford update with gating.
#pragma once

#include <voxfuse/core/types.hpp>
#include <voxfuse/fusion/elevation_map.hpp>

#include <limits>
#include <optional>
#include <vector>

namespace voxfuse {

struct CloudIntegrationConfig {
  /// Range-dependent sensor noise sigma(r) = noise_a_m + noise_b * r, r = distance to the sensor origin [m].
  /// With both 0 (default) the cell keeps a Welford mean and sample variance of its points; otherwise a 1D
  /// Kalman filter with measurement variance sigma(r)^2 and the variance layer is its posterior variance.
  double noise_a_m = 0.0;
  double noise_b = 0.0;  ///< [m per m of range]
  /// A point is gated (moves min/max only) when (z - mean)^2 / (variance + sigma(r)^2 + gate_floor_m^2)
  /// exceeds gate_mahalanobis^2, once the cell holds gate_min_count points. 0 disables the gate.
  double gate_mahalanobis = 4.0;
  int gate_min_count = 3;
  double gate_floor_m = 0.05;  ///< spread always tolerated, e.g. slope within one cell [m]
  double min_range_m = 0.0;    ///< points nearer the sensor origin are dropped [m]
  double max_range_m = std::numeric_limits<double>::infinity();  ///< and points farther [m]
  /// Sensor position for ranges; default: the translation of T_world_sensor.
  std::optional<Eigen::Vector3d> sensor_origin_world;
  int num_threads = 0;  ///< 0 = OpenMP default; the result does not depend on it
};

struct CloudIntegrationStats {
  size_t points_in = 0;
  size_t points_fused = 0;    ///< updated mean and variance
  size_t points_gated = 0;    ///< outliers: min/max only
  size_t points_dropped = 0;  ///< not finite, out of range or beyond the cell index range
  size_t cells_touched = 0;
  size_t cells_created = 0;
};

/// Transforms `points_sensor` by T_world_sensor, rasterises them onto the map's cells and fuses each cell's points
/// in input order, so the map is identical for any thread count. Sets the map origin on first use (see
/// ElevationMapConfig::origin_world). Coordinates are handled in double relative to the origin, so
/// georeferenced input keeps sub-millimetre precision.
/// `height_variance_m2` (optional, one per point): each point's own height variance [m^2], used instead of
/// sigma(r)^2 and fused by the Kalman filter (sensors whose error is known per point, such as stereo, where it
/// grows with depth squared; voxfuse::stereo::HeightVariances).
/// @throw voxfuse::Error on a non-finite pose, invalid config values, or variances of another count, negative
/// or not finite.
CloudIntegrationStats IntegrateCloud(ElevationMap& map, const PointCloud& points_sensor, const Pose& T_world_sensor,
                                     double timestamp_s, const CloudIntegrationConfig& config = {},
                                     const std::vector<double>* height_variance_m2 = nullptr);

}  // namespace voxfuse
