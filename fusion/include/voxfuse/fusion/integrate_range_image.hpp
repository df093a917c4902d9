// TSDF integration of an organised lidar scan (a range image with its beam layout) into a Volume.
#pragma once

#include <voxfuse/core/volume.hpp>
#include <voxfuse/fusion/integrate_scan.hpp>
#include <voxfuse/fusion/integration_config.hpp>

#include <vector>

namespace voxfuse {

/// One revolution (or a sector) of a multi-beam lidar, sensor frame x forward, z up. Row r is the beam at
/// elevation beam_elevation_deg[r]; column c is the azimuth azimuth_start_deg + c * azimuth_step_deg
/// (counter-clockwise from x; a negative step runs clockwise). Each bin covers the directions nearer to it than
/// to its neighbours: halfway to the adjacent beams (the outer beams as far out again) and half a step either
/// side in azimuth; when |step| * cols = 360 the columns wrap around.
struct LidarRangeImage {
  int rows = 0, cols = 0;
  std::vector<float> range_m;              ///< rows * cols, row-major; 0, NaN or Inf = no return [m]
  std::vector<double> beam_elevation_deg;  ///< one per row, strictly increasing or strictly decreasing [deg]
  double azimuth_start_deg = 0.0;          ///< azimuth of column 0 [deg]
  double azimuth_step_deg = 0.0;           ///< column spacing [deg]; 0 = 360 / cols
  std::vector<Eigen::Vector3f> colors;     ///< empty, or rows * cols RGB in [0, 1] (fused when integrate_color)
};

/// Fuses an organised scan seen from T_world_sensor with the same projective leaf update as IntegrateScan
/// (config.azimuth_resolution_deg and beam_elevations_deg are not used: the image carries its layout). Bins
/// with range outside [min_range_m, max_range_m] are no return. Deterministic for any num_threads.
/// @throw voxfuse::Error (before anything is written) on an inconsistent image (sizes, beam angles outside
/// (-90, 90) or not monotonic, more than 360 degrees of columns), invalid parameters or pose, or when a return
/// lies beyond the volume's index range.
IntegrationStats IntegrateRangeImage(Volume& volume, const LidarRangeImage& image, const Pose& T_world_sensor,
                                     const ScanIntegrationConfig& config = {});

}  // namespace voxfuse
