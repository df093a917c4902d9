// Region of interest: keep the points of a cloud inside a box (axis-aligned, oriented, or centroid-relative).
#pragma once

#include "voxfuse/core/types.hpp"

#include <Eigen/Core>

#include <variant>
#include <vector>

namespace voxfuse::recognition {

/// Axis-aligned box in the cloud frame; a point p is inside when min_m <= p <= max_m component-wise.
struct AxisAlignedBox {
  Eigen::Vector3d min_m = Eigen::Vector3d::Constant(-1.0);
  Eigen::Vector3d max_m = Eigen::Vector3d::Constant(1.0);
};

/// Box centred at T_cloud_box's origin, its edges along T_cloud_box's axes; inside when |T_box_cloud * p| <=
/// half_extents_m component-wise.
struct OrientedBox {
  Pose T_cloud_box = Pose::Identity();
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Constant(1.0);
};

/// Axis-aligned box [c + min_offset_m, c + max_offset_m] around the centroid c of the cloud's finite points,
/// e.g. to drop the support frame below an engine (min_offset_m.z() = -0.1) or the far side of it.
struct CentroidRelativeBox {
  Eigen::Vector3d min_offset_m = Eigen::Vector3d::Constant(-1.0);
  Eigen::Vector3d max_offset_m = Eigen::Vector3d::Constant(1.0);
};

using Roi = std::variant<AxisAlignedBox, OrientedBox, CentroidRelativeBox>;

struct CropResult {
  PointCloud cloud;          ///< kept points with their normals/colors; T_cloud_sensor copied
  std::vector<int> indices;  ///< index in the input of each kept point, ascending
};

/// Keeps the finite points inside the box (normals and colors follow their points).
/// @throw voxfuse::Error if a box has min > max or a negative half extent.
CropResult CropToBox(const PointCloud& cloud, const AxisAlignedBox& box);
CropResult CropToBox(const PointCloud& cloud, const OrientedBox& box);
/// An empty cloud (or one without finite points) gives an empty result.
CropResult CropToBox(const PointCloud& cloud, const CentroidRelativeBox& box);
CropResult CropToRoi(const PointCloud& cloud, const Roi& roi);

/// Centroid of the finite points (zero for an empty cloud).
Eigen::Vector3d Centroid(const PointCloud& cloud);

}  // namespace voxfuse::recognition
