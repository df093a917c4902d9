// voxfuse info MAP.vdb: what a map holds.
#include "args.hpp"
#include "command.hpp"
#include "json.hpp"

#include <voxfuse/io/vdb_io.hpp>

#include <iostream>

namespace voxfuse::cli {
namespace {

int Run(const std::vector<std::string>& raw) {
  Args args("voxfuse info MAP.vdb [--json]", {{"json", "print one JSON object instead of text", false, false, ""}}, raw,
            1);
  if (args.help()) {
    std::cout << "Prints a map's metadata, bounding box, active voxels and memory.\n\n" << args.HelpText();
    return 0;
  }
  if (args.positionals().size() != 1) throw UsageError("expected one MAP.vdb argument");
  const std::string path = args.positionals()[0];
  const io::VolumeInfo info = io::ReadVolumeInfo(path);
  const Volume volume = io::LoadVolume(path);
  const Eigen::AlignedBox3d box = volume.BoundingBoxWorld();
  const size_t active = volume.ActiveVoxelCount();
  const size_t bytes = volume.MemoryBytes();

  if (args.Has("json")) {
    JsonObject json;
    json.Add("file", path)
        .Add("voxel_size_m", info.config.voxel_size_m)
        .Add("truncation_m", info.config.truncation_m)
        .Add("units", info.config.units)
        .Add("voxfuse_version", info.voxfuse_version)
        .Add("created_utc", info.created_utc)
        .Add("has_color", info.has_color)
        .Add("active_voxels", active)
        .Add("leaves", volume.LeafCount())
        .Add("memory_bytes", bytes)
        .Add("bytes_per_active_voxel", active ? static_cast<double>(bytes) / active : 0.0);
    if (!box.isEmpty()) {
      json.AddRaw("bbox_min_m", "[" + JsonNumber(box.min().x()) + ", " + JsonNumber(box.min().y()) + ", " +
                                    JsonNumber(box.min().z()) + "]");
      json.AddRaw("bbox_max_m", "[" + JsonNumber(box.max().x()) + ", " + JsonNumber(box.max().y()) + ", " +
                                    JsonNumber(box.max().z()) + "]");
    }
    std::cout << json.str() << "\n";
    return 0;
  }
  std::cout << "map            " << path << "\n"
            << "voxel size     " << info.config.voxel_size_m << " " << info.config.units << "\n"
            << "truncation     " << info.config.truncation_m << " " << info.config.units << "\n"
            << "written by     voxfuse " << info.voxfuse_version << " at " << info.created_utc << "\n"
            << "colour         " << (info.has_color ? "yes" : "no") << "\n"
            << "active voxels  " << active << " in " << volume.LeafCount() << " leaves\n"
            << "memory         " << bytes / (1024.0 * 1024.0) << " MiB ("
            << (active ? static_cast<double>(bytes) / active : 0.0) << " bytes per active voxel)\n";
  if (box.isEmpty()) {
    std::cout << "bounding box   (empty map)\n";
  } else {
    std::cout << "bounding box   [" << box.min().transpose() << "] .. [" << box.max().transpose() << "] "
              << info.config.units << "\n";
  }
  return 0;
}

const bool kRegistered = RegisterCommand({"info", "print a map's metadata, bounding box, voxels and memory", Run});

}  // namespace
}  // namespace voxfuse::cli
