// Test helpers: read real PCD clouds (voxfuse io) and convert voxfuse points/normals to PCL clouds.
#pragma once

#include "cloud_files.hpp"
#include "voxfuse/core/types.hpp"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace voxfuse::test {

inline pcl::PointCloud<pcl::PointXYZ>::Ptr ToPclPoints(const std::vector<Eigen::Vector3d>& points) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : points)
    out->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())));
  return out;
}

inline pcl::PointCloud<pcl::Normal>::Ptr ToPclNormals(const std::vector<Eigen::Vector3d>& normals) {
  pcl::PointCloud<pcl::Normal>::Ptr out(new pcl::PointCloud<pcl::Normal>);
  for (const auto& n : normals)
    out->push_back(pcl::Normal(static_cast<float>(n.x()), static_cast<float>(n.y()), static_cast<float>(n.z())));
  return out;
}

}  // namespace voxfuse::test
