#include <voxfuse/io/vdb_io.hpp>

#include <voxfuse/io/atomic_file.hpp>

#include "file_util.hpp"

#include <openvdb/io/File.h>

#include <chrono>
#include <ctime>
#include <mutex>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using detail::Fail;

constexpr const char* kTsdfName = "tsdf";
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
  if (!value) Fail(file, std::string("not a voxfuse map: file metadata '") + name + "' is missing or has the wrong type");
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
    Fail(file, "voxel_size_m and truncation_m must be positive, got " + std::to_string(config.voxel_size_m) +
                   " and " + std::to_string(config.truncation_m));
  return config;
}

std::string OptionalString(const openvdb::MetaMap& meta, const char* name) {
  const auto value = meta.getMetadata<openvdb::StringMetadata>(name);
  return value ? value->value() : std::string();
}

}  // namespace

void SaveVolume(const Volume& volume, const fs::path& file) {
  InitializeOpenVdb();
  openvdb::GridPtrVec grids;
  // Shallow copies share the trees (nothing is modified); renaming them does not touch the caller's grids.
  auto tsdf = volume.tsdf_ptr()->copy();
  tsdf->setName(kTsdfName);
  auto weight = volume.weight_ptr()->copy();
  weight->setName(kWeightName);
  grids.push_back(tsdf);
  grids.push_back(weight);
  if (volume.color()) {
    auto color = const_cast<openvdb::Vec3fGrid*>(volume.color())->copy();  // shallow, tree shared read-only
    color->setName(kColorName);
    grids.push_back(color);
  }
  for (auto& grid : grids) grid->setSaveFloatAsHalf(false);  // keep voxels bit-exact

  openvdb::MetaMap meta;
  meta.insertMeta("voxel_size_m", openvdb::DoubleMetadata(volume.voxel_size_m()));
  meta.insertMeta("truncation_m", openvdb::DoubleMetadata(volume.truncation_m()));
  meta.insertMeta("units", openvdb::StringMetadata(volume.config().units));
  meta.insertMeta("voxfuse_version", openvdb::StringMetadata(VOXFUSE_VERSION));
  meta.insertMeta("created_utc", openvdb::StringMetadata(NowIso8601Utc()));

  WriteAtomically(file, [&](const fs::path& temporary) {
    try {
      openvdb::io::File vdb(temporary.string());
      vdb.write(grids, meta);
      vdb.close();
    } catch (const openvdb::Exception& e) {
      Fail(file, std::string("cannot write VDB file: ") + e.what());
    }
  });
}

Volume LoadVolume(const fs::path& file) {
  InitializeOpenVdb();
  openvdb::io::File vdb(file.string());
  OpenOrFail(vdb, file);
  try {
    const VolumeConfig config = ConfigFromMeta(*vdb.getMetadata(), file);
    if (!vdb.hasGrid(kTsdfName) || !vdb.hasGrid(kWeightName))
      Fail(file, "not a voxfuse map: grids 'tsdf' and 'weight' are required");
    auto tsdf = openvdb::gridPtrCast<Volume::Grid>(vdb.readGrid(kTsdfName));
    auto weight = openvdb::gridPtrCast<Volume::Grid>(vdb.readGrid(kWeightName));
    if (!tsdf || !weight) Fail(file, "grids 'tsdf' and 'weight' must be float grids");
    openvdb::Vec3fGrid::Ptr color;
    if (vdb.hasGrid(kColorName)) {
      color = openvdb::gridPtrCast<openvdb::Vec3fGrid>(vdb.readGrid(kColorName));
      if (!color) Fail(file, "grid 'color' must be a Vec3f grid");
    }
    vdb.close();
    Volume volume = [&] {
      try {
        return Volume(config, tsdf, weight);
      } catch (const Error& e) {
        Fail(file, std::string("inconsistent map: ") + e.what());
      }
    }();
    if (color) {
      volume.EnableColor();
      volume.color()->setTree(color->treePtr());
      volume.color()->setTransform(color->transformPtr());
    }
    return volume;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    Fail(file, std::string("corrupt or truncated VDB file (") + e.what() + ")");
  }
}

VolumeInfo ReadVolumeInfo(const fs::path& file) {
  InitializeOpenVdb();
  openvdb::io::File vdb(file.string());
  OpenOrFail(vdb, file);
  try {
    VolumeInfo info;
    const auto meta = vdb.getMetadata();
    info.config = ConfigFromMeta(*meta, file);
    info.voxfuse_version = OptionalString(*meta, "voxfuse_version");
    info.created_utc = OptionalString(*meta, "created_utc");
    if (!vdb.hasGrid(kTsdfName) || !vdb.hasGrid(kWeightName))
      Fail(file, "not a voxfuse map: grids 'tsdf' and 'weight' are required");
    info.has_color = vdb.hasGrid(kColorName);
    const auto tsdf_meta = vdb.readGridMetadata(kTsdfName);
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
