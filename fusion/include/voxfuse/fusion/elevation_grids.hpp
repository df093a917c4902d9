// An ElevationMap as named OpenVDB grids on the k = 0 slab: the lossless exchange format with io/ (files, rasters).
#pragma once

#include <voxfuse/fusion/elevation_map.hpp>

#include <openvdb/openvdb.h>

namespace voxfuse {

/// One grid per layer, voxel (i, j, 0) = cell (i, j), transform: voxel size = cell size, index (0, 0, 0) centred at
/// origin + (c/2, c/2, 0). Float layers "mean_m", "variance_m2", "min_m", "max_m" (heights relative to the
/// origin z), Int32 "count" and "gated", Double "time_s"; only observed cells are active. The "mean_m" grid carries
/// metadata "voxfuse_dem" = true, "cell_size_m" (double), "origin_world" (Vec3d, exact), "units" (string).
openvdb::GridPtrVec ElevationMapToGrids(const ElevationMap& map);

/// Inverse of ElevationMapToGrids (bit-exact layers; cells in grid order rather than insertion order).
/// @throw voxfuse::Error when a layer or the metadata is missing or the layers disagree in topology.
ElevationMap ElevationMapFromGrids(const openvdb::GridPtrVec& grids);

}  // namespace voxfuse
