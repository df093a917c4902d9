// Fills a Volume with the exact truncated SDF of an analytic shape, for tests with known answers.
#pragma once

#include <voxfuse/core/volume.hpp>

#include <algorithm>
#include <functional>

namespace voxfuse::test {

/// Sets every voxel of `box_world` whose |sdf| < band_m to the clamped SDF with weight 1 (active).
inline void FillAnalytic(Volume& volume, const std::function<double(const Eigen::Vector3d&)>& sdf,
                         const Eigen::AlignedBox3d& box_world, double band_m) {
  const double voxel = volume.voxel_size_m();
  const float trunc = static_cast<float>(volume.truncation_m());
  auto tsdf = volume.tsdf().getAccessor();
  auto weight = volume.weight().getAccessor();
  const Eigen::Vector3i lo = (box_world.min() / voxel).array().floor().cast<int>();
  const Eigen::Vector3i hi = (box_world.max() / voxel).array().ceil().cast<int>();
  for (int i = lo.x(); i <= hi.x(); ++i)
    for (int j = lo.y(); j <= hi.y(); ++j)
      for (int k = lo.z(); k <= hi.z(); ++k) {
        const double d = sdf(Eigen::Vector3d(i, j, k) * voxel);
        if (std::abs(d) >= band_m) continue;
        tsdf.setValueOn(openvdb::Coord(i, j, k), std::clamp(static_cast<float>(d), -trunc, trunc));
        weight.setValueOn(openvdb::Coord(i, j, k), 1.0f);
      }
}

inline double SphereSdf(const Eigen::Vector3d& p, const Eigen::Vector3d& centre, double radius) {
  return (p - centre).norm() - radius;
}

/// Exact SDF of an axis-aligned box with half extents h centred at c.
inline double BoxSdf(const Eigen::Vector3d& p, const Eigen::Vector3d& c, const Eigen::Vector3d& h) {
  const Eigen::Vector3d q = (p - c).cwiseAbs() - h;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

}  // namespace voxfuse::test
