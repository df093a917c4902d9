// Maps on disk: a Volume as an OpenVDB .vdb file with grids "tsdf", "weight" (and "color") plus metadata.
#pragma once

#include <voxfuse/core/volume.hpp>

#include <cstdint>
#include <filesystem>
#include <string>

namespace voxfuse::io {

/// What a .vdb map holds, read from its header and grid descriptors without loading voxels.
struct VolumeInfo {
  VolumeConfig config;                   ///< voxel_size_m, truncation_m and units from the file metadata
  std::string voxfuse_version;           ///< version of the library that wrote the file
  std::string created_utc;               ///< ISO 8601 time of writing, e.g. "2026-12-12T20:30:00Z"
  bool has_color = false;                ///< a "color" grid is present
  std::uint64_t active_voxel_count = 0;  ///< active voxels of the "tsdf" grid (from OpenVDB's stats metadata)
};

/// Writes the volume's grids and metadata (voxel_size_m, truncation_m, units, voxfuse_version, created_utc)
/// atomically: an existing file is replaced only once the new one is complete. Values are stored at full float
/// precision, so LoadVolume() returns bit-identical voxels.
/// @throw voxfuse::Error naming the file when it cannot be written.
void SaveVolume(const Volume& volume, const std::filesystem::path& file);

/// Reads a map written by SaveVolume().
/// @throw voxfuse::Error naming the file when it is missing, not a VDB file, truncated or corrupt, lacks the
/// "tsdf"/"weight" grids or the voxfuse metadata, or its grids disagree with each other.
Volume LoadVolume(const std::filesystem::path& file);

/// Metadata only (fast: voxel data is not read). @throw voxfuse::Error as LoadVolume().
VolumeInfo ReadVolumeInfo(const std::filesystem::path& file);

}  // namespace voxfuse::io
