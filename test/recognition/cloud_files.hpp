// Test helper: the finite points of a real cloud file (voxfuse io), without its normals and colours.
#pragma once

#include "voxfuse/core/types.hpp"
#include "voxfuse/io/point_cloud_io.hpp"

#include <string>
#include <utility>

namespace voxfuse::test {

inline PointCloud LoadPcd(const std::string& path) {
  PointCloud in = io::ReadPointCloud(path);
  PointCloud out;
  out.points = std::move(in.points);
  out.T_cloud_sensor = in.T_cloud_sensor;
  return out;
}

}  // namespace voxfuse::test
