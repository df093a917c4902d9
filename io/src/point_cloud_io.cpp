#include <voxfuse/io/point_cloud_io.hpp>

#include <voxfuse/io/kitti.hpp>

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
  detail::Fail(file, "unknown point cloud extension '." + ext + "' (expected .pcd, .ply or .bin)");
}

PointCloud ReadPointCloud(const std::filesystem::path& file) { return ReadPointCloudWithInfo(file).cloud; }

}  // namespace voxfuse::io
