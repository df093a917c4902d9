// GeoTIFF written and read by hand (no GDAL): little-endian baseline TIFF, float32 bands, strips, georeferencing.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace voxfuse::io {

/// A north-up float raster: pixel (col, row) covers [x0 + col sx, x0 + (col+1) sx) x (y0 - (row+1) sy, y0 - row sy].
struct GeoRaster {
  int width = 0;
  int height = 0;
  std::vector<std::vector<float>> bands;  ///< each width * height, row-major, row 0 = north
  double top_left_x = 0.0;                ///< world x of the top-left corner of the top-left pixel
  double top_left_y = 0.0;                ///< world y of that corner (the maximum y)
  double pixel_size_x = 1.0;              ///< [world units]
  double pixel_size_y = 1.0;              ///< positive; rows go south
  float nodata = -9999.0f;                ///< written as GDAL_NODATA
  int epsg = 0;                           ///< projected CRS code; 0 = user-defined (32767)
  /// Linear unit of x, y and the values: "m" (EPSG 9001), "ft" (9002) or "us-ft" (9003).
  std::string linear_unit = "m";
  std::string citation = "voxfuse";  ///< GTCitationGeoKey text (ASCII)
};

/// Writes `raster` as an uncompressed GeoTIFF: SampleFormat float (3), PlanarConfiguration separate (2), strips of
/// about 64 KiB, ModelPixelScaleTag, ModelTiepointTag (pixel corner (0, 0) -> top-left corner), GeoKeyDirectoryTag
/// (GTModelType projected, GTRasterType PixelIsArea, ProjectedCSType, ProjLinearUnits, citation) and
/// GDAL_NODATA. Atomic (temporary file, then rename).
/// @throw voxfuse::Error naming the file on an inconsistent raster, an unknown unit or a failed write.
void WriteGeoTiff(const std::filesystem::path& file, const GeoRaster& raster);

/// Reads a little-endian or big-endian uncompressed strip TIFF with float32 samples (chunky or planar), with the
/// georeferencing tags if present (enough for files from WriteGeoTiff and GDAL's default GTiff output).
/// @throw voxfuse::Error naming the file when missing, truncated, compressed, tiled or not float32.
GeoRaster ReadGeoTiff(const std::filesystem::path& file);

/// The raw GeoKey directory of a GeoTIFF (4 shorts per key after the 4-short header), for checks.
std::vector<std::uint16_t> ReadGeoKeys(const std::filesystem::path& file);

}  // namespace voxfuse::io
