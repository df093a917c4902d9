// Airborne lidar tiles: LAS 1.0-1.4, point data formats 0-10, uncompressed or LAZ-compressed (io/laz.hpp).
#pragma once

#include <voxfuse/core/types.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace voxfuse::io {

/// A length unit declared by the file's georeferencing (GeoTIFF keys or WKT).
struct LasUnit {
  std::string name;              ///< "metre", "US survey foot", "foot" or the WKT spelling
  double metres_per_unit = 1.0;  ///< e.g. 0.30480060960121924 for the US survey foot
};

struct LasHeaderInfo {
  int version_major = 1;
  int version_minor = 2;
  int point_format = 0;           ///< 0-10
  int record_length = 0;          ///< bytes per point record (may exceed the format's minimum: extra bytes)
  std::uint64_t point_count = 0;  ///< from the 1.4 64-bit field when set, else the legacy 32-bit field
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  Eigen::AlignedBox3d bounds;  ///< header min/max, file units (world coordinates, not local)
  std::string system_identifier;
  std::string generating_software;
  bool has_geotiff_keys = false;           ///< LASF_Projection 34735 present
  bool has_wkt = false;                    ///< LASF_Projection 2112 (OGC WKT) present
  int epsg = 0;                            ///< ProjectedCSTypeGeoKey (3072) when present, else 0
  std::optional<LasUnit> horizontal_unit;  ///< ProjLinearUnitsGeoKey 3076 or the PROJCS UNIT of the WKT
  std::optional<LasUnit> vertical_unit;    ///< VerticalUnitsGeoKey 4099 or the VERT_CS UNIT of the WKT
};

struct LasCloud {
  /// Local origin subtracted from every point, in file units: the header minimum rounded down to a whole unit
  /// (or LasReadConfig::origin). Coordinates of millions of units thus keep sub-millimetre precision as floats.
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> points;       ///< file units, relative to `origin`: world = origin + point
  std::vector<std::uint8_t> classification;  ///< ASPRS class per point (formats 0-5: low 5 bits)
  std::vector<std::uint16_t> intensity;
  std::vector<double> gps_time;         ///< empty when the point format has none (0, 2)
  std::vector<Eigen::Vector3f> colors;  ///< RGB in [0, 1] for formats 2, 3, 5, 7, 8, 10, else empty
  LasHeaderInfo header;
  size_t size() const { return points.size(); }
};

struct LasReadConfig {
  std::optional<Eigen::Vector3d> origin;  ///< local origin [file units]; default: floor of the header minimum
};

/// Reads a LAS file, or a LAZ file (point format byte with bit 7 set, decoded by LazReader, see io/laz.hpp).
/// Coordinates = int32 record * scale + offset (header), then minus the origin.
/// @throw voxfuse::Error naming the file when it is missing, not LAS ("LASF"), an unknown point format, has a
/// record length shorter than the format needs, or holds fewer point records than the header counts
/// (truncated); for LAZ also as LazReader throws (a LAZ item or version this decoder does not support, a bad
/// LASzip VLR, chunk table or chunk), and for a .laz file whose points are not compressed ("not supported").
LasCloud ReadLas(const std::filesystem::path& file, const LasReadConfig& config = {});

struct LasWriteConfig {
  Eigen::Vector3d scale = Eigen::Vector3d::Constant(0.001);  ///< coordinate resolution [cloud units], > 0
  std::optional<Eigen::Vector3d> offset;  ///< default: the cloud's minimum rounded down to a whole unit
};

/// Writes `cloud` as uncompressed LAS 1.2: point format 2 (colours as 16-bit) when it has colours, else 0; every
/// point a single return of class 0 (never classified). Atomic.
/// @throw voxfuse::Error naming the file when a scale is not positive, a coordinate is not finite or does not
/// fit the int32 record at this scale and offset, or the write fails.
void WriteLas(const std::filesystem::path& file, const PointCloud& cloud, const LasWriteConfig& config = {});

/// Writes the points of a LAS or LAZ file as uncompressed LAS, record for record, keeping the header fields,
/// VLRs (less the LASzip VLR) and 1.4 EVLRs: LAZ -> LAS is lossless. Decodes in bounded memory. Atomic.
/// @throw voxfuse::Error naming the input as ReadLas does, or the output when the write fails.
void WriteLasRecordsOf(const std::filesystem::path& input, const std::filesystem::path& output);

}  // namespace voxfuse::io
