#include <voxfuse/registration/cloud_prep.hpp>

#include <voxfuse/core/error.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <tuple>
#include <vector>

namespace voxfuse {

PointCloud CropNearSensor(const PointCloud& cloud, double min_range_m) {
  Require(min_range_m >= 0.0 && std::isfinite(min_range_m), "CropNearSensor: min_range_m must be >= 0");
  PointCloud out;
  out.T_cloud_sensor = cloud.T_cloud_sensor;
  out.points.reserve(cloud.size());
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

namespace {

/// Integer voxel coordinate of p.
Eigen::Array3d VoxelCoord(const Eigen::Vector3d& p, double voxel_m) { return (p / voxel_m).array().floor(); }

}  // namespace

PointCloud VoxelDownsample(const PointCloud& cloud, double voxel_m, double min_range_m) {
  Require(voxel_m > 0.0 && std::isfinite(voxel_m), "VoxelDownsample: voxel_m must be positive");
  Require(min_range_m >= 0.0 && std::isfinite(min_range_m), "VoxelDownsample: min_range_m must be >= 0");
  const Eigen::Vector3d sensor =
      cloud.T_cloud_sensor ? Eigen::Vector3d(cloud.T_cloud_sensor->translation()) : Eigen::Vector3d::Zero();
  const double min_sq = min_range_m * min_range_m;
  // Kept points and the range of their voxel coordinates.
  std::vector<std::uint32_t> kept;
  kept.reserve(cloud.size());
  Eigen::Array3d lo = Eigen::Array3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d& p = cloud.points[i];
    if (!p.allFinite() || !((p - sensor).squaredNorm() >= min_sq)) continue;
    const Eigen::Array3d v = VoxelCoord(p, voxel_m);
    lo = lo.min(v);
    hi = hi.max(v);
    kept.push_back(static_cast<std::uint32_t>(i));
  }
  // Sort (voxel, index) pairs: one 64-bit key of 21 bits per axis (numeric order = (x, y, z) order) when the
  // extent allows it (2^21 voxels per axis), which sorts several times faster than coordinate tuples.
  constexpr double kAxisRange = 2097152.0;  // 2^21
  const bool packed = kept.empty() || ((hi - lo).maxCoeff() < kAxisRange && cloud.size() < (1ull << 32));
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
  using Key = std::tuple<long long, long long, long long>;
  std::vector<std::pair<Key, size_t>> wide;  // fallback for larger extents
  if (packed) {
    keyed.reserve(kept.size());
    for (const std::uint32_t i : kept) {
      const Eigen::Array3d v = VoxelCoord(cloud.points[i], voxel_m) - lo;
      keyed.push_back({(static_cast<std::uint64_t>(v.x()) << 42) | (static_cast<std::uint64_t>(v.y()) << 21) |
                           static_cast<std::uint64_t>(v.z()),
                       i});
    }
    std::sort(keyed.begin(), keyed.end());
  } else {
    wide.reserve(kept.size());
    for (const std::uint32_t i : kept) {
      const Eigen::Array3d v = VoxelCoord(cloud.points[i], voxel_m);
      wide.push_back({Key{static_cast<long long>(v.x()), static_cast<long long>(v.y()), static_cast<long long>(v.z())},
                      i});
    }
    std::sort(wide.begin(), wide.end());
  }
  const size_t n_kept = kept.size();
  const auto index = [&](size_t k) { return packed ? size_t{keyed[k].second} : wide[k].second; };
  const auto same_voxel = [&](size_t a, size_t b) {
    return packed ? keyed[a].first == keyed[b].first : wide[a].first == wide[b].first;
  };
  PointCloud out;
  out.T_cloud_sensor = cloud.T_cloud_sensor;
  const bool normals = cloud.HasNormals();
  const bool colors = !cloud.colors.empty() && cloud.colors.size() == cloud.size();
  out.points.reserve(n_kept / 2);
  for (size_t a = 0; a < n_kept;) {
    size_t b = a;
    Eigen::Vector3d sum_p = Eigen::Vector3d::Zero(), sum_n = Eigen::Vector3d::Zero();
    Eigen::Vector3f sum_c = Eigen::Vector3f::Zero();
    for (; b < n_kept && same_voxel(a, b); ++b) {
      const size_t i = index(b);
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
