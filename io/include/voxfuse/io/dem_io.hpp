// Elevation maps on disk: the layer grids as .vdb (lossless), GeoTIFF, 16-bit PNG height map, hillshade preview.
#pragma once

#include <voxfuse/io/geotiff.hpp>

#include <openvdb/openvdb.h>

#include <filesystem>
#include <string>

namespace voxfuse::io {

/// A DEM resampled onto a north-up raster: band 0 elevation (world z), band 1 variance; nodata where unobserved.
/// Built from the layer grids of fusion's ElevationMapToGrids() (io does not depend on fusion).
struct DemRaster {
  GeoRaster raster;
  double min_elevation = 0.0;  ///< over observed cells [world units]
  double max_elevation = 0.0;
  size_t observed_cells = 0;
};

/// Largest raster DemRasterFromGrids builds by default: 2^26 cells (an 8192 x 8192 tile, 512 MB for the two float
/// bands). Larger surveys go in tiles (python: voxfuse.distributed.dem_tiles).
inline constexpr std::size_t kDefaultMaxDemRasterCells = std::size_t{1} << 26;

/// Converts the "mean_m"/"variance_m2" grids (and their metadata) to a raster covering the observed cells;
/// elevation = origin z + mean, in double, narrowed to float32; `epsg` 0 = user-defined CRS.
/// @throw voxfuse::Error when a layer or the DEM metadata is missing, no cell is observed, or the raster would
/// hold more than `max_cells` cells (checked before allocating; message "raster of W x H cells").
DemRaster DemRasterFromGrids(const openvdb::GridPtrVec& grids, int epsg = 0,
                             std::size_t max_cells = kDefaultMaxDemRasterCells);

/// Writes the elevation map grids as an OpenVDB file (full float precision; atomic).
/// @throw voxfuse::Error naming the file when it cannot be written or the grids are not a DEM.
void SaveElevationGrids(const openvdb::GridPtrVec& grids, const std::filesystem::path& file);
/// Reads grids written by SaveElevationGrids. @throw voxfuse::Error naming the file when missing, not a VDB file
/// or not an elevation map.
openvdb::GridPtrVec LoadElevationGrids(const std::filesystem::path& file);

/// GeoTIFF with band 1 elevation and band 2 variance (see WriteGeoTiff).
void WriteDemGeoTiff(const std::filesystem::path& file, const DemRaster& dem);

/// 16-bit grey PNG: value v > 0 means z = offset + v * scale, 0 = unobserved. The scale is 1 mm unless the range
/// needs coarser steps (range / 65534). Writes `file` and `file` + ".json" ({"scale", "offset", "nodata",
/// "units", "top_left_x", "top_left_y", "cell_size"}). Atomic. @throw voxfuse::Error naming the file.
void WriteDemPng16(const std::filesystem::path& file, const DemRaster& dem);

struct HillshadeConfig {
  double azimuth_deg = 315.0;  ///< light from the north-west (clockwise from north)
  double altitude_deg = 45.0;  ///< above the horizon
  double z_factor = 1.0;       ///< vertical exaggeration
};

/// Colour preview: hypsometric tint (blue-green-brown-white by elevation) times Lambertian hillshade from
/// finite differences; unobserved cells black. Atomic. @throw voxfuse::Error naming the file.
void WriteHillshadePng(const std::filesystem::path& file, const DemRaster& dem, const HillshadeConfig& config = {});

}  // namespace voxfuse::io
