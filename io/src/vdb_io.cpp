#include <voxfuse/io/vdb_io.hpp>

#include <voxfuse/io/atomic_file.hpp>

#include "file_util.hpp"
#include "vdb_check.hpp"

#include <openvdb/io/File.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <mutex>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using detail::Fail;

constexpr const char* kPackedName = "tsdf_weight";  // voxfuse 0.2: one Int32 grid (VoxelCodec)
constexpr const char* kTsdfName = "tsdf";           // voxfuse 0.1: float TSDF + float weight grids
constexpr const char* kWeightName = "weight";
constexpr const char* kColorName = "color";

void InitializeOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

std::string NowIso8601Utc() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof(buffer), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

template <typename MetaT, typename ValueT>
ValueT RequireMeta(const openvdb::MetaMap& meta, const char* name, const fs::path& file) {
  const auto value = meta.getMetadata<MetaT>(name);
  if (!value)
    Fail(file, std::string("not a voxfuse map: file metadata '") + name + "' is missing or has the wrong type");
  return value->value();
}

// Opens the file, mapping every OpenVDB failure (not a VDB file, bad header) to a voxfuse::Error.
void OpenOrFail(openvdb::io::File& vdb, const fs::path& file) {
  detail::RequireRegularFile(file, "VDB file");
  try {
    // Delayed loading memory-maps the file and defers reads; we want all errors to surface here.
    vdb.open(/*delayLoad=*/false);
  } catch (const std::exception& e) {
    Fail(file, std::string("cannot open as a VDB file (") + e.what() + ")");
  }
}

VolumeConfig ConfigFromMeta(const openvdb::MetaMap& meta, const fs::path& file) {
  VolumeConfig config;
  config.voxel_size_m = RequireMeta<openvdb::DoubleMetadata, double>(meta, "voxel_size_m", file);
  config.truncation_m = RequireMeta<openvdb::DoubleMetadata, double>(meta, "truncation_m", file);
  config.units = RequireMeta<openvdb::StringMetadata, std::string>(meta, "units", file);
  if (!(config.voxel_size_m > 0.0) || !(config.truncation_m > 0.0))
    Fail(file, "voxel_size_m and truncation_m must be positive, got " + std::to_string(config.voxel_size_m) + " and " +
                   std::to_string(config.truncation_m));
  return config;
}

// Maps from voxfuse 0.2 on record their size; older ones are read as they are.
void RequireRecordedSize(const openvdb::MetaMap& meta, const fs::path& file) {
  const auto bytes = meta.getMetadata<openvdb::Int64Metadata>("file_bytes");
  if (!bytes) return;
  const auto actual = static_cast<std::int64_t>(fs::file_size(file));
  if (actual != bytes->value())
    Fail(file, "truncated or altered map: " + std::to_string(actual) + " bytes, but it was written with " +
                   std::to_string(bytes->value()));
}

std::string OptionalString(const openvdb::MetaMap& meta, const char* name) {
  const auto value = meta.getMetadata<openvdb::StringMetadata>(name);
  return value ? value->value() : std::string();
}

// A map written before the compact grid: float TSDF and weight grids of one topology, packed on load.
Volume::Grid::Ptr PackLegacyGrids(const VolumeConfig& config, const openvdb::FloatGrid& tsdf,
                                  const openvdb::FloatGrid& weight, const fs::path& file) {
  if (tsdf.transform() != weight.transform())
    Fail(file, "inconsistent map: tsdf and weight grids have different transforms");
  Volume empty(config);
  const VoxelCodec& codec = empty.codec();
  auto grid = Volume::Grid::create(empty.grid().background());
  grid->setName(kPackedName);
  grid->setTransform(tsdf.transform().copy());
  auto acc = grid->getAccessor();
  auto w = weight.getConstAccessor();
  for (auto v = tsdf.cbeginValueOn(); v; ++v) {
    if (!v.isVoxelValue()) Fail(file, "legacy map holds active tiles; re-save it with voxfuse 0.1 after pruning off");
    const float wt = w.getValue(v.getCoord());
    if (!std::isfinite(*v) || !std::isfinite(wt) || wt < 0.0f)
      Fail(file, "corrupt legacy map: non-finite or negative voxel at " + v.getCoord().asVec3i().str());
    acc.setValueOn(v.getCoord(), codec.Pack(*v, std::min(wt, VoxelCodec::kMaxWeight)));
  }
  return grid;
}

}  // namespace

void SaveVolume(const Volume& volume, const fs::path& file) {
  InitializeOpenVdb();
  openvdb::GridCPtrVec grids;
  // Volume names its grids "tsdf_weight" and "color" (the names LoadVolume looks for).
  grids.push_back(volume.grid_ptr());
  if (const auto color = volume.color_ptr()) grids.push_back(color);

  openvdb::MetaMap meta;
  meta.insertMeta("voxel_size_m", openvdb::DoubleMetadata(volume.voxel_size_m()));
  meta.insertMeta("truncation_m", openvdb::DoubleMetadata(volume.truncation_m()));
  meta.insertMeta("units", openvdb::StringMetadata(volume.config().units));
  meta.insertMeta("voxel_encoding", openvdb::StringMetadata("sdf:int16*truncation/32767,weight:uint16/64"));
  meta.insertMeta("voxfuse_version", openvdb::StringMetadata(VOXFUSE_VERSION));
  meta.insertMeta("created_utc", openvdb::StringMetadata(NowIso8601Utc()));

  // The file's own size goes into its metadata so a truncated copy is refused before OpenVDB reads a grid
  // (its decompressors trust the stream's sizes). Written twice: the Int64 field has the same size either way.
  // Then the CRC-32 of the whole file goes into file_crc32, written as 0 (vdb_check.hpp).
  meta.insertMeta(detail::kVdbChecksumField, openvdb::Int64Metadata(0));
  WriteAtomically(file, [&](const fs::path& temporary) {
    try {
      std::int64_t bytes = 0;
      for (int pass = 0; pass < 2; ++pass) {
        meta.removeMeta("file_bytes");
        meta.insertMeta("file_bytes", openvdb::Int64Metadata(bytes));
        openvdb::io::File vdb(temporary.string());
        vdb.write(grids, meta);
        vdb.close();
        const auto written = static_cast<std::int64_t>(fs::file_size(temporary));
        if (pass == 1 && written != bytes) Fail(file, "cannot write VDB file: its size changed between passes");
        bytes = written;
      }
      detail::SealVdbFile(temporary);
    } catch (const openvdb::Exception& e) {
      Fail(file, std::string("cannot write VDB file: ") + e.what());
    }
  });
}

Volume LoadVolume(const fs::path& file, UnsealedMaps unsealed) {
  InitializeOpenVdb();
  detail::CheckVdbFile(file, unsealed == UnsealedMaps::kRefuse);
  openvdb::io::File vdb(file.string());
  OpenOrFail(vdb, file);
  try {
    const VolumeConfig config = ConfigFromMeta(*vdb.getMetadata(), file);
    RequireRecordedSize(*vdb.getMetadata(), file);
    Volume::Grid::Ptr grid;
    if (vdb.hasGrid(kPackedName)) {
      grid = openvdb::gridPtrCast<Volume::Grid>(vdb.readGrid(kPackedName));
      if (!grid) Fail(file, std::string("grid '") + kPackedName + "' must be an Int32 grid");
    } else if (vdb.hasGrid(kTsdfName) && vdb.hasGrid(kWeightName)) {
      auto tsdf = openvdb::gridPtrCast<openvdb::FloatGrid>(vdb.readGrid(kTsdfName));
      auto weight = openvdb::gridPtrCast<openvdb::FloatGrid>(vdb.readGrid(kWeightName));
      if (!tsdf || !weight) Fail(file, "grids 'tsdf' and 'weight' must be float grids");
      grid = PackLegacyGrids(config, *tsdf, *weight, file);
    } else {
      Fail(file, std::string("not a voxfuse map: grid '") + kPackedName +
                     "' (or, from voxfuse 0.1, grids 'tsdf' and 'weight') is required");
    }
    openvdb::Vec3fGrid::Ptr color;
    if (vdb.hasGrid(kColorName)) {
      color = openvdb::gridPtrCast<openvdb::Vec3fGrid>(vdb.readGrid(kColorName));
      if (!color) Fail(file, "grid 'color' must be a Vec3f grid");
    }
    vdb.close();
    try {
      Volume volume(config, grid);
      if (color) volume.SetColor(color);
      return volume;
    } catch (const Error& e) {
      Fail(file, std::string("inconsistent map: ") + e.what());
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    Fail(file, std::string("corrupt or truncated VDB file (") + e.what() + ")");
  }
}

VolumeInfo ReadVolumeInfo(const fs::path& file, UnsealedMaps unsealed) {
  InitializeOpenVdb();
  detail::CheckVdbFile(file, unsealed == UnsealedMaps::kRefuse);
  openvdb::io::File vdb(file.string());
  OpenOrFail(vdb, file);
  try {
    VolumeInfo info;
    const auto meta = vdb.getMetadata();
    info.config = ConfigFromMeta(*meta, file);
    RequireRecordedSize(*meta, file);
    info.voxfuse_version = OptionalString(*meta, "voxfuse_version");
    info.created_utc = OptionalString(*meta, "created_utc");
    const bool packed = vdb.hasGrid(kPackedName);
    if (!packed && !(vdb.hasGrid(kTsdfName) && vdb.hasGrid(kWeightName)))
      Fail(file, std::string("not a voxfuse map: grid '") + kPackedName +
                     "' (or, from voxfuse 0.1, grids 'tsdf' and 'weight') is required");
    info.has_color = vdb.hasGrid(kColorName);
    const auto tsdf_meta = vdb.readGridMetadata(packed ? kPackedName : kTsdfName);
    if (const auto count = tsdf_meta->getMetadata<openvdb::Int64Metadata>(openvdb::GridBase::META_FILE_VOXEL_COUNT))
      info.active_voxel_count = static_cast<std::uint64_t>(count->value());
    vdb.close();
    return info;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    Fail(file, std::string("corrupt or truncated VDB file (") + e.what() + ")");
  }
}

}  // namespace voxfuse::io
