// Terrain features derived on demand from an ElevationMap: slope, roughness, step height, traversability.
#pragma once

#include <voxfuse/fusion/elevation_map.hpp>

#include <vector>

namespace voxfuse {

/// Thresholds of the traversability score. A cell is untraversable (score 0) when any feature exceeds its
/// critical value; otherwise score = 1 - sum_k w_k * feature_k / critical_k with the weights summing to 1.
struct TraversabilityConfig {
  double window_radius_m = 0.3;        ///< plane-fit neighbourhood: cells whose centre is within this radius [m]
  int min_cells = 4;                   ///< observed cells needed for a plane fit (else slope/roughness invalid)
  double critical_slope_deg = 30;      ///< steepest traversable slope [deg]
  double critical_step_m = 0.3;        ///< highest traversable step to an 8-neighbour [m]
  double critical_roughness_m = 0.05;  ///< largest traversable RMS residual of the plane fit [m]
  double slope_weight = 0.5;
  double step_weight = 0.25;
  double roughness_weight = 0.25;
  int num_threads = 0;  ///< 0 = OpenMP default (for the whole-map overload)
};

struct TerrainFeatures {
  bool valid = false;           ///< false when the cell is unobserved or the window holds too few cells
  float slope_rad = 0.0f;       ///< angle of the least-squares plane z = a x + b y + c to the horizontal [rad]
  float roughness_m = 0.0f;     ///< RMS residual of that plane over the window [m]
  float step_m = 0.0f;          ///< largest |mean difference| to an observed 8-neighbour [m]
  float traversability = 0.0f;  ///< [0, 1], 1 = flat and smooth
};

/// Features of one cell. @throw voxfuse::Error on invalid config values.
TerrainFeatures TerrainFeaturesAt(const ElevationMap& map, const CellKey& key, const TraversabilityConfig& config = {});

/// Features of every cell, in the order of map.cells(); parallel, deterministic.
std::vector<TerrainFeatures> ComputeTerrainFeatures(const ElevationMap& map, const TraversabilityConfig& config = {});

}  // namespace voxfuse
