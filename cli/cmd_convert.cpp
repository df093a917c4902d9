// voxfuse convert --in FILE --out FILE: between the point cloud formats voxfuse reads and writes.
#include "args.hpp"
#include "command.hpp"
#include "json.hpp"

#include <voxfuse/io/las.hpp>
#include <voxfuse/io/point_cloud_io.hpp>

#include <chrono>
#include <iostream>

namespace voxfuse::cli {
namespace {

namespace fs = std::filesystem;

std::string Extension(const fs::path& file) {
  std::string ext = file.extension().string();
  if (!ext.empty()) ext.erase(0, 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::string Triple(const Eigen::Vector3d& v) {
  return "[" + JsonNumber(v.x()) + ", " + JsonNumber(v.y()) + ", " + JsonNumber(v.z()) + "]";
}

int Run(const std::vector<std::string>& raw) {
  Args args("voxfuse convert --in FILE --out FILE [--json]",
            {{"in", "input cloud: .las, .laz, .ply, .pcd or .bin (KITTI)", true, false, ""},
             {"out", "output cloud: .ply, .pcd (x y z as double) or .las", true, false, ""},
             {"json", "print one JSON object instead of text", false, false, ""}},
            raw);
  if (args.help()) {
    std::cout << "Converts a point cloud between formats, keeping coordinates in double precision (LAS/LAZ to LAS\n"
                 "copies every record unchanged: LAZ -> LAS is lossless).\n\n"
              << args.HelpText();
    return 0;
  }
  const fs::path in = args.Get("in"), out = args.Get("out");
  const std::string in_ext = Extension(in), out_ext = Extension(out);
  if (out_ext == "laz") throw UsageError("--out: LAZ output is not supported (voxfuse reads LAZ, writes LAS)");
  if (out_ext != "ply" && out_ext != "pcd" && out_ext != "las")
    throw UsageError("--out: unknown extension '." + out_ext + "' (expected .ply, .pcd or .las)");
  const auto start = std::chrono::steady_clock::now();

  const bool lidar = in_ext == "las" || in_ext == "laz";
  PointCloud cloud;
  size_t outside_header_bounds = 0;
  if (lidar) {
    const io::LasCloud las = io::ReadLas(in);
    // World coordinates in double: the origin is a whole number of units, the points a few units from it.
    cloud.points.reserve(las.size());
    for (const auto& p : las.points) cloud.points.push_back(las.origin + p);
    cloud.colors = las.colors;
    // Half a quantum of slack: header bounds are often written from rounded values.
    const Eigen::Vector3d slack = 0.5 * las.header.scale.cwiseAbs();
    const Eigen::AlignedBox3d header(las.header.bounds.min() - slack, las.header.bounds.max() + slack);
    for (const auto& p : cloud.points) outside_header_bounds += header.contains(p) ? 0 : 1;
  } else {
    cloud = io::ReadPointCloud(in);
  }
  io::CloudWriteConfig write;
  write.float64_coordinates = true;
  if (out_ext == "ply")
    io::WritePointCloudPly(out, cloud, write);
  else if (out_ext == "pcd")
    io::WritePcd(out, cloud, write);
  else if (lidar)
    io::WriteLasRecordsOf(in, out);
  else
    io::WriteLas(out, cloud);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  Eigen::AlignedBox3d box;
  for (const auto& p : cloud.points) box.extend(p);
  if (args.Has("json")) {
    JsonObject json;
    json.Add("in", in.string()).Add("out", out.string()).Add("points", cloud.size());
    if (!box.isEmpty()) json.AddRaw("bounds_min", Triple(box.min())).AddRaw("bounds_max", Triple(box.max()));
    if (lidar) json.Add("points_outside_header_bounds", outside_header_bounds);
    json.Add("seconds", seconds);
    std::cout << json.str() << "\n";
  } else {
    std::cout << "wrote " << cloud.size() << " points to " << out.string() << " in " << seconds << " s\n";
    if (!box.isEmpty()) std::cout << "bounds [" << box.min().transpose() << "] .. [" << box.max().transpose() << "]\n";
    if (lidar && outside_header_bounds > 0)
      std::cout << "warning: " << outside_header_bounds << " points lie outside the LAS header's bounds\n";
  }
  return 0;
}

const bool kRegistered = RegisterCommand({"convert", "convert a point cloud between LAS/LAZ, PLY and PCD", Run});

}  // namespace
}  // namespace voxfuse::cli
