// Point clouds on disk: PCD (v0.7, ascii / binary / binary_compressed) and PLY (ascii / binary LE / BE).
#pragma once

#include <voxfuse/core/types.hpp>

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace voxfuse::io {

/// What the file said, beside the points kept.
struct PointCloudFileInfo {
  std::string format;               ///< "pcd ascii", "pcd binary", "pcd binary_compressed", "ply ascii", ...
  std::vector<std::string> fields;  ///< per-point fields / vertex properties in file order
  size_t points_in_file = 0;        ///< POINTS (PCD) or vertex count (PLY)
  size_t dropped_non_finite = 0;    ///< points dropped for a NaN/Inf coordinate (or normal, when normals are read)
  int width = 0;                    ///< PCD WIDTH (organised clouds: image columns); PLY: points_in_file
  int height = 1;                   ///< PCD HEIGHT
};

struct PointCloudRead {
  PointCloud cloud;
  PointCloudFileInfo info;
};

/// Reads by extension: .pcd -> ReadPcd, .ply -> ReadPly, .bin -> KITTI scan (io/kitti.hpp), .las / .laz -> ReadLas.
/// @throw voxfuse::Error naming the file for an unknown extension or any problem the readers report.
PointCloud ReadPointCloud(const std::filesystem::path& file);
PointCloudRead ReadPointCloudWithInfo(const std::filesystem::path& file);

/// PCD v0.7. Required fields x y z (float32 or float64; integer types are converted); optional normal_x normal_y
/// normal_z and rgb / rgba (packed 0x00RRGGBB, stored as F or U 4 bytes); other fields (intensity, curvature...)
/// are skipped. DATA ascii, binary (array of structures) and binary_compressed (LZF, structure of arrays).
/// Points with a non-finite coordinate (PCL's marker for invalid pixels of organised clouds), or a non-finite
/// normal when normals are present, are dropped and counted. VIEWPOINT tx ty tz qw qx qy qz -> T_cloud_sensor.
/// @throw voxfuse::Error naming the file: missing file, bad header, missing x/y/z, size/count mismatches,
/// truncated or corrupt data.
PointCloudRead ReadPcd(const std::filesystem::path& file);

/// PLY "element vertex" with x y z (float or double), optional nx ny nz and red green blue (uchar -> /255, or
/// float in [0, 1]); other elements (faces, range_grid, ...) are skipped. ascii (LF or CRLF), binary_little_endian,
/// binary_big_endian. Non-finite points are dropped and counted.
/// @throw voxfuse::Error naming the file as ReadPcd.
PointCloudRead ReadPly(const std::filesystem::path& file);

struct CloudWriteConfig {
  bool float64_coordinates = false;  ///< store x y z as double (keeps sub-mm precision far from the origin)
};

/// Binary little-endian PLY: x y z, nx ny nz (if HasNormals), red green blue uchar (if colours). Atomic.
/// @throw voxfuse::Error naming the file when normals/colours do not match the point count or the write fails.
void WritePointCloudPly(const std::filesystem::path& file, const PointCloud& cloud,
                        const CloudWriteConfig& config = {});

/// PCD v0.7 DATA binary: x y z [normal_x normal_y normal_z] [rgb as packed F 4]; VIEWPOINT from T_cloud_sensor
/// (identity when unset). Atomic. @throw voxfuse::Error naming the file.
void WritePcd(const std::filesystem::path& file, const PointCloud& cloud, const CloudWriteConfig& config = {});

}  // namespace voxfuse::io
