// Test fixture: a Volume holding a simulator scene's exact SDF in the truncation band (no fusion involved).
#pragma once

#include <voxfuse/core/volume.hpp>
#include <voxfuse/sim/scene.hpp>

#include <algorithm>
#include <cmath>

namespace voxfuse::test {

/// Fills every 8^3 leaf inside `region` that can hold |sdf| < truncation with the scene's exact SDF, clamped to
/// +-truncation, weight `weight`. Voxels behind the surface deeper than the truncation stay inactive, like fusion.
inline Volume AnalyticSdfVolume(const sim::Scene& scene, const VolumeConfig& config,
                                const Eigen::AlignedBox3d& region, float weight = 10.0f) {
  Volume volume(config);
  const double vs = config.voxel_size_m, trunc = config.truncation_m;
  const double leaf_m = 8.0 * vs;
  auto tsdf = volume.tsdf().getAccessor();
  auto w = volume.weight().getAccessor();
  const Eigen::Vector3i lo = (region.min() / leaf_m).array().floor().cast<int>();
  const Eigen::Vector3i hi = (region.max() / leaf_m).array().ceil().cast<int>();
  const double half_diag = std::sqrt(3.0) * 0.5 * leaf_m;
  for (int a = lo.x(); a <= hi.x(); ++a)
    for (int b = lo.y(); b <= hi.y(); ++b)
      for (int c = lo.z(); c <= hi.z(); ++c) {
        const Eigen::Vector3d centre = (Eigen::Vector3d(a, b, c) * 8.0 + Eigen::Vector3d::Constant(3.5)) * vs;
        if (std::abs(scene.SignedDistance(centre)) > trunc + half_diag) continue;
        for (int i = 0; i < 8; ++i)
          for (int j = 0; j < 8; ++j)
            for (int k = 0; k < 8; ++k) {
              const openvdb::Coord ijk(a * 8 + i, b * 8 + j, c * 8 + k);
              const double d = scene.SignedDistance(Eigen::Vector3d(ijk.x(), ijk.y(), ijk.z()) * vs);
              if (d < -trunc) continue;
              tsdf.setValueOn(ijk, static_cast<float>(std::min(d, trunc)));
              w.setValueOn(ijk, weight);
            }
      }
  return volume;
}

}  // namespace voxfuse::test
