// Internal: the leaf-projection core shared by IntegrateScan and IntegrateRangeImage.
#pragma once

#include <voxfuse/core/volume.hpp>
#include <voxfuse/core/parallel.hpp>
#include <voxfuse/fusion/integrate_scan.hpp>
#include <voxfuse/fusion/integration_config.hpp>

#include <omp.h>

#include <string>

#include "range_image.hpp"

namespace voxfuse::fusion_detail {

struct SphericalFuseParams {
  double min_range_m = 0.0;  ///< carving clears free space from here on [m]
  Weighting weighting = Weighting::kConstant;
  float max_weight = 256.0f;
  bool space_carving = false;
  int num_threads = 1;
};

/// The fusion settings of a scan config; 0 threads = the OpenMP default.
inline SphericalFuseParams FuseParamsOf(const ScanIntegrationConfig& config) {
  SphericalFuseParams p;
  p.min_range_m = config.min_range_m;
  p.weighting = config.weighting;
  p.max_weight = config.max_weight;
  p.space_carving = config.space_carving;
  p.num_threads = ThreadCount(config.num_threads);
  return p;
}

/// Marks the 8^3 leaves that can hold a voxel centre projecting into a non-empty bin within the band
/// [range - truncation, range + truncation] (with carving: [min_range, range + truncation]), then updates
/// every voxel of those leaves in parallel with the projective SDF (bin range - voxel range), clamped to
/// +truncation in carved free space and skipped below -truncation. Colour when image.rgb is filled.
/// Fills image.nb_min / nb_max. The caller has checked that sensor + (image.max_range + truncation + one leaf) stays in the index range.
IntegrationStats FuseSpherical(Volume& volume, SphericalImage& image, const Pose& T_world_sensor,
                               const SphericalFuseParams& params);

/// Throws voxfuse::Error (naming `fn`) when a sphere of radius `reach_m` about the sensor leaves the index range.
void RequireReachInRange(const std::string& fn, const Volume& volume, const Pose& T_world_sensor, double reach_m);

}  // namespace voxfuse::fusion_detail
