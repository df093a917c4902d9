// Maps on disk: a Volume as an OpenVDB .vdb file with the packed grid "tsdf_weight" (and "color") plus metadata.
// OpenVDB's reader trusts its input, so every read first checks the file's structure against its size and, for
// maps sealed by voxfuse 0.3 or later, its CRC-32: a damaged or truncated map is refused before OpenVDB parses it.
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

/// Writes the volume's grids and metadata (voxel_size_m, truncation_m, units, voxfuse_version, created_utc,
/// file_bytes, file_crc32: the file's size and CRC-32) atomically: an existing file is replaced only once the new one is complete. Values are stored at full float
/// precision, so LoadVolume() returns bit-identical voxels.
/// @throw voxfuse::Error naming the file when it cannot be written.
void SaveVolume(const Volume& volume, const std::filesystem::path& file);

/// Maps without a checksum (written before voxfuse 0.3, or by another tool): their grids go to OpenVDB unchecked,
/// which a hostile file can crash. kRefuse is for files from untrusted sources.
enum class UnsealedMaps { kLoad, kRefuse };

/// Reads a map written by SaveVolume() (or by voxfuse 0.1: float "tsdf" and "weight" grids, packed on load).
/// @throw voxfuse::Error naming the file when it is missing, not a VDB file, truncated or corrupt (size or
/// checksum mismatch, lengths beyond its end), unsealed under kRefuse, lacks the grids or the voxfuse metadata,
/// or its grids disagree with each other.
Volume LoadVolume(const std::filesystem::path& file, UnsealedMaps unsealed = UnsealedMaps::kLoad);

/// Metadata only (voxel data is not parsed; the checksum is verified). @throw voxfuse::Error as LoadVolume().
VolumeInfo ReadVolumeInfo(const std::filesystem::path& file, UnsealedMaps unsealed = UnsealedMaps::kLoad);

}  // namespace voxfuse::io
