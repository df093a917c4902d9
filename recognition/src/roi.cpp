// Box cropping of point clouds.
#include "voxfuse/recognition/roi.hpp"

#include "voxfuse/core/error.hpp"

namespace voxfuse::recognition {
namespace {

template <typename Inside>
CropResult Crop(const PointCloud& cloud, Inside inside) {
  CropResult result;
  result.cloud.T_cloud_sensor = cloud.T_cloud_sensor;
  const bool normals = cloud.HasNormals();
  const bool colors = cloud.colors.size() == cloud.points.size() && !cloud.colors.empty();
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    const Eigen::Vector3d& p = cloud.points[i];
    if (!p.allFinite() || !inside(p)) continue;
    result.indices.push_back(static_cast<int>(i));
    result.cloud.points.push_back(p);
    if (normals) result.cloud.normals.push_back(cloud.normals[i]);
    if (colors) result.cloud.colors.push_back(cloud.colors[i]);
  }
  return result;
}

}  // namespace

Eigen::Vector3d Centroid(const PointCloud& cloud) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  size_t count = 0;
  for (const Eigen::Vector3d& p : cloud.points) {
    if (!p.allFinite()) continue;
    sum += p;
    ++count;
  }
  return count > 0 ? Eigen::Vector3d(sum / static_cast<double>(count)) : Eigen::Vector3d::Zero();
}

CropResult CropToBox(const PointCloud& cloud, const AxisAlignedBox& box) {
  Require((box.min_m.array() <= box.max_m.array()).all(), "CropToBox: axis-aligned box has min_m > max_m");
  return Crop(cloud, [&](const Eigen::Vector3d& p) {
    return (p.array() >= box.min_m.array()).all() && (p.array() <= box.max_m.array()).all();
  });
}

CropResult CropToBox(const PointCloud& cloud, const OrientedBox& box) {
  Require((box.half_extents_m.array() >= 0.0).all(), "CropToBox: oriented box has a negative half extent");
  const Pose T_box_cloud = box.T_cloud_box.inverse();
  return Crop(cloud, [&](const Eigen::Vector3d& p) {
    return ((T_box_cloud * p).cwiseAbs().array() <= box.half_extents_m.array()).all();
  });
}

CropResult CropToBox(const PointCloud& cloud, const CentroidRelativeBox& box) {
  Require((box.min_offset_m.array() <= box.max_offset_m.array()).all(),
          "CropToBox: centroid-relative box has min_offset_m > max_offset_m");
  const Eigen::Vector3d c = Centroid(cloud);
  return CropToBox(cloud, AxisAlignedBox{c + box.min_offset_m, c + box.max_offset_m});
}

CropResult CropToRoi(const PointCloud& cloud, const Roi& roi) {
  return std::visit([&](const auto& box) { return CropToBox(cloud, box); }, roi);
}

}  // namespace voxfuse::recognition
