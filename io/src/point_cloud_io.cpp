#include <voxfuse/io/point_cloud_io.hpp>

#include <voxfuse/io/kitti.hpp>
#include <voxfuse/io/las.hpp>

#include "file_util.hpp"

namespace voxfuse::io {

PointCloudRead ReadPointCloudWithInfo(const std::filesystem::path& file) {
  const std::string ext = detail::LowerExtension(file);
  if (ext == "pcd") return ReadPcd(file);
  if (ext == "ply") return ReadPly(file);
  if (ext == "bin") {
    PointCloudRead result;
    result.cloud = ReadKittiScan(file);
    result.info.format = "kitti bin";
    result.info.fields = {"x", "y", "z", "intensity"};
    result.info.points_in_file = result.cloud.size();
    result.info.width = static_cast<int>(result.cloud.size());
    return result;
  }
  if (ext == "las" || ext == "laz") {
    // World coordinates (origin + local point) in double; LAS colours are already in [0, 1].
    const LasCloud las = ReadLas(file);
    PointCloudRead result;
    result.cloud.points.reserve(las.size());
    for (const auto& p : las.points) result.cloud.points.push_back(las.origin + p);
    result.cloud.colors = las.colors;
    result.info.format = ext + " point format " + std::to_string(las.header.point_format);
    result.info.fields = {"x", "y", "z"};
    result.info.points_in_file = las.size();
    result.info.width = static_cast<int>(las.size());
    return result;
  }
  detail::Fail(file, "unknown point cloud extension '." + ext + "' (expected .pcd, .ply, .bin, .las or .laz)");
}

PointCloud ReadPointCloud(const std::filesystem::path& file) { return ReadPointCloudWithInfo(file).cloud; }

}  // namespace voxfuse::io
