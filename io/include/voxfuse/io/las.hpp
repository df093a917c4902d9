// Airborne lidar tiles: LAS 1.0-1.4, point data formats 0-10, uncompressed or LAZ-compressed (io/laz.hpp).
#pragma once

#include <voxfuse/core/types.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <filesystem>
#include <memory>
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

/// Bounds policy of every LAS/LAZ reader here: a point whose world coordinate lies outside the header's bounds
/// by more than one scale step (writers may round the bounds to the coordinate resolution) is rejected with an
/// error naming the file and the point: such records are corrupt, or the header does not describe them.
/// Headers with non-finite bounds are not checked.
struct LasStreamConfig {
  LasReadConfig read;
  size_t las_batch_points = 65536;  ///< uncompressed LAS: records per batch, >= 1 (LAZ: one LazReader batch)
  int num_threads = 0;              ///< LAZ chunks decoded in parallel; 0 = voxfuse::ThreadCount default
  size_t laz_chunks_per_batch = 0;  ///< LAZ chunks per batch; 0 = 2 per thread (LazReadConfig)
};

/// Streams the points of a LAS or LAZ file in file order, batch by batch, in memory bounded by the batch: for
/// LAS `las_batch_points` records, for LAZ `laz_chunks_per_batch` chunks (at most batch_point_bound() points).
/// The one way every reader here gets its records (ReadLas, WriteLasRecordsOf, `voxfuse dem`). Not thread-safe.
class LasPointReader {
 public:
  /// Reads the header (and for LAZ the LASzip VLR and chunk table).
  /// @throw voxfuse::Error naming the file as ReadLas does, including a header point count larger than the
  /// file can hold (before any point buffer is allocated).
  explicit LasPointReader(const std::filesystem::path& file, const LasStreamConfig& config = {});
  ~LasPointReader();
  LasPointReader(LasPointReader&&) noexcept;
  LasPointReader& operator=(LasPointReader&&) noexcept;

  const LasHeaderInfo& header() const;
  /// Local origin subtracted from every point (LasCloud::origin).
  const Eigen::Vector3d& origin() const;

  /// Replaces `records` with the next batch of raw point records (header().record_length bytes each); false,
  /// `records` empty, after the last. @throw voxfuse::Error naming the file: truncated data, a corrupt LAZ
  /// chunk, a point outside the header bounds (see LasStreamConfig).
  bool NextRecords(std::string& records);
  /// The next batch as a LasCloud (points relative to origin(), header set). Colours are the raw 16-bit
  /// values (0-65535), not scaled to [0, 1]: the scale depends on the whole file (ReadLas applies it).
  bool Next(LasCloud& batch);

  std::uint64_t points_read() const;
  /// Most points one batch held so far: the streaming memory counter, never above batch_point_bound().
  std::uint64_t peak_batch_points() const;
  /// Upper bound of a batch's points: las_batch_points, or the LAZ batch's chunks times the largest chunk.
  std::uint64_t batch_point_bound() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Reads a LAS file, or a LAZ file (a point format byte 0-10 with bit 0x80 set and a LASzip VLR, decoded by
/// LazReader, see io/laz.hpp), through LasPointReader. Coordinates = int32 record * scale + offset (header),
/// then minus the origin.
/// @throw voxfuse::Error naming the file when it is missing, not LAS ("LASF"), an unknown or unsupported point
/// format byte (named), has a record length shorter than the format needs, holds fewer point records than the
/// header counts (truncated), or a point outside the header bounds (see LasStreamConfig); for LAZ also as LazReader throws (a LAZ item or version this decoder does not support, a bad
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
