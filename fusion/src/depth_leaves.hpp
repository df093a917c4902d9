// Internal: which 8^3 leaves a depth image's truncation band (or carved frustum) can reach.
#pragma once

#include <voxfuse/core/types.hpp>

#include <openvdb/openvdb.h>

#include <cmath>
#include <vector>

namespace voxfuse::fusion_detail {

struct DepthBand {
  double voxel_size_m = 0.0;
  double truncation_m = 0.0;
  double min_depth_m = 0.0;
  double max_depth_m = 0.0;
  bool space_carving = false;
  /// World box [m] the visited leaves must meet (DepthIntegrationConfig::box_min_m / box_max_m).
  Eigen::Vector3d box_min_m = Eigen::Vector3d::Constant(-INFINITY);
  Eigen::Vector3d box_max_m = Eigen::Vector3d::Constant(INFINITY);
};

struct DepthLeaves {
  std::vector<openvdb::Coord> origins;  ///< sorted, unique leaf origins
  size_t valid_pixels = 0;
};

/// Conservative leaf set: every voxel whose centre projects (nearest pixel) into a valid pixel with
/// |z - depth| <= truncation (or, with carving, z between min_depth and depth + truncation) lies in one of the
/// returned leaves. Works on 8x8 pixel tiles, split into quadrants where their depth spread is large; each
/// tile's frustum slab is intersected with candidate leaf boxes by plane tests. Only leaves meeting the band's
/// box are returned, and those are exactly the ones an unbounded band returns there. Read-only.
/// @throw voxfuse::Error when the frustum of the valid pixels leaves the volume's index range.
DepthLeaves CollectDepthLeaves(const DepthImage& depth, const PinholeCamera& camera, const Pose& T_world_camera,
                               const DepthBand& band, int num_threads);

}  // namespace voxfuse::fusion_detail
