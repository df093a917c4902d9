#include <voxfuse/core/types.hpp>

namespace voxfuse {

PointCloud Transformed(const PointCloud& cloud, const Pose& T_to_from) {
  PointCloud out;
  out.points.reserve(cloud.points.size());
  for (const auto& p : cloud.points) out.points.push_back(T_to_from * p);
  const Eigen::Matrix3d R = T_to_from.linear();
  out.normals.reserve(cloud.normals.size());
  for (const auto& n : cloud.normals) out.normals.push_back(R * n);
  out.colors = cloud.colors;
  if (cloud.T_cloud_sensor) out.T_cloud_sensor = T_to_from * *cloud.T_cloud_sensor;
  return out;
}

}  // namespace voxfuse
