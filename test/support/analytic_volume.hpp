// Fills a Volume with the exact truncated SDF of an analytic shape or a simulator scene, for tests with known
// answers (no fusion involved).
#pragma once

#include <voxfuse/core/volume.hpp>
#include <voxfuse/sim/scene.hpp>

#include <algorithm>
#include <cmath>
#include <functional>

namespace voxfuse::test {

using SdfFunction = std::function<double(const Eigen::Vector3d&)>;

/// Sets every voxel centred in `box_world` with -behind_m < sdf < front_m active, with the SDF clamped to
/// +-truncation and weight `weight`, in the 8^3 leaves whose centre lies within leaf_reach_m plus the leaf's
/// half diagonal of the surface. sdf must be a true distance (1-Lipschitz), so with leaf_reach_m >=
/// max(behind_m, front_m) no qualifying voxel is skipped; a smaller reach keeps whole leaves around the surface.
inline void FillSdfBand(Volume& volume, const SdfFunction& sdf, const Eigen::AlignedBox3d& box_world, double behind_m,
                        double front_m, double leaf_reach_m, float weight) {
  const double vs = volume.voxel_size_m();
  const float trunc = static_cast<float>(volume.truncation_m());
  const double half_diag = std::sqrt(3.0) * 4.0 * vs, reach = leaf_reach_m + half_diag;
  auto acc = volume.grid().getAccessor();
  const VoxelCodec& codec = volume.codec();
  const Eigen::Vector3i lo = (box_world.min() / vs).array().ceil().cast<int>();
  const Eigen::Vector3i hi = (box_world.max() / vs).array().floor().cast<int>();
  auto leaf_of = [](int v) { return v >= 0 ? v / 8 : -((-v + 7) / 8); };
  for (int a = leaf_of(lo.x()); a <= leaf_of(hi.x()); ++a)
    for (int b = leaf_of(lo.y()); b <= leaf_of(hi.y()); ++b)
      for (int c = leaf_of(lo.z()); c <= leaf_of(hi.z()); ++c) {
        const Eigen::Vector3d centre = (Eigen::Vector3d(a, b, c) * 8.0 + Eigen::Vector3d::Constant(3.5)) * vs;
        if (std::abs(sdf(centre)) >= reach) continue;
        for (int i = std::max(a * 8, lo.x()); i <= std::min(a * 8 + 7, hi.x()); ++i)
          for (int j = std::max(b * 8, lo.y()); j <= std::min(b * 8 + 7, hi.y()); ++j)
            for (int k = std::max(c * 8, lo.z()); k <= std::min(c * 8 + 7, hi.z()); ++k) {
              const double d = sdf(Eigen::Vector3d(i, j, k) * vs);
              if (!(d > -behind_m && d < front_m)) continue;
              acc.setValueOn(openvdb::Coord(i, j, k),
                             codec.Pack(std::clamp(static_cast<float>(d), -trunc, trunc), weight));
            }
      }
}

/// Every voxel of `box_world` with |sdf| < band_m, weight 1.
inline void FillAnalytic(Volume& volume, const SdfFunction& sdf, const Eigen::AlignedBox3d& box_world, double band_m) {
  FillSdfBand(volume, sdf, box_world, band_m, band_m, band_m, 1.0f);
}

/// A volume holding a simulator scene's exact SDF over `region` rounded out to whole leaves (so surfaces on
/// its boundary, such as a room's walls, keep their back side), in the leaves that can hold |sdf| <
/// truncation: like fusion, voxels behind the surface deeper than the truncation stay inactive, and the free
/// space of those leaves is observed (clamped to +truncation).
inline Volume AnalyticSdfVolume(const sim::Scene& scene, const VolumeConfig& config, const Eigen::AlignedBox3d& region,
                                float weight = 10.0f) {
  Volume volume(config);
  const double leaf_m = 8.0 * config.voxel_size_m;
  const Eigen::AlignedBox3d leaves((region.min() / leaf_m).array().floor() * leaf_m,
                                   ((region.max() / leaf_m).array().ceil() + 1.0) * leaf_m);
  FillSdfBand(
      volume, [&](const Eigen::Vector3d& p) { return scene.SignedDistance(p); }, leaves, config.truncation_m, INFINITY,
      config.truncation_m, weight);
  return volume;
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
