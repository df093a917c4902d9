#include <voxfuse/registration/cloud_prep.hpp>

#include <voxfuse/core/error.hpp>

#include <algorithm>
#include <cmath>
#include <tuple>

namespace voxfuse {

PointCloud CropNearSensor(const PointCloud& cloud, double min_range_m) {
  Require(min_range_m >= 0.0 && std::isfinite(min_range_m), "CropNearSensor: min_range_m must be >= 0");
  PointCloud out;
  out.T_cloud_sensor = cloud.T_cloud_sensor;
  const Eigen::Vector3d sensor =
      cloud.T_cloud_sensor ? Eigen::Vector3d(cloud.T_cloud_sensor->translation()) : Eigen::Vector3d::Zero();
  const double min_sq = min_range_m * min_range_m;
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (!((cloud.points[i] - sensor).squaredNorm() >= min_sq)) continue;  // also drops non-finite points
    out.points.push_back(cloud.points[i]);
    if (cloud.HasNormals()) out.normals.push_back(cloud.normals[i]);
    if (cloud.colors.size() == cloud.size()) out.colors.push_back(cloud.colors[i]);
  }
  return out;
}

PointCloud VoxelDownsample(const PointCloud& cloud, double voxel_m) {
  Require(voxel_m > 0.0 && std::isfinite(voxel_m), "VoxelDownsample: voxel_m must be positive");
  using Key = std::tuple<long long, long long, long long>;
  std::vector<std::pair<Key, size_t>> keyed;
  keyed.reserve(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d& p = cloud.points[i];
    if (!p.allFinite()) continue;
    keyed.push_back(
        {Key{static_cast<long long>(std::floor(p.x() / voxel_m)), static_cast<long long>(std::floor(p.y() / voxel_m)),
             static_cast<long long>(std::floor(p.z() / voxel_m))},
         i});
  }
  std::sort(keyed.begin(), keyed.end());
  PointCloud out;
  out.T_cloud_sensor = cloud.T_cloud_sensor;
  const bool normals = cloud.HasNormals();
  const bool colors = !cloud.colors.empty() && cloud.colors.size() == cloud.size();
  for (size_t a = 0; a < keyed.size();) {
    size_t b = a;
    Eigen::Vector3d sum_p = Eigen::Vector3d::Zero(), sum_n = Eigen::Vector3d::Zero();
    Eigen::Vector3f sum_c = Eigen::Vector3f::Zero();
    for (; b < keyed.size() && std::get<0>(keyed[b].first) == std::get<0>(keyed[a].first) &&
           keyed[b].first == keyed[a].first;
         ++b) {
      const size_t i = keyed[b].second;
      sum_p += cloud.points[i];
      if (normals) sum_n += cloud.normals[i];
      if (colors) sum_c += cloud.colors[i];
    }
    const double n = static_cast<double>(b - a);
    out.points.push_back(sum_p / n);
    if (normals) out.normals.push_back(sum_n.norm() > 0 ? Eigen::Vector3d(sum_n.normalized()) : sum_n);
    if (colors) out.colors.push_back(sum_c / static_cast<float>(n));
    a = b;
  }
  return out;
}

}  // namespace voxfuse
