// The heart of voxfuse: a sparse truncated signed distance volume on OpenVDB grids.
#pragma once

#include <voxfuse/core/types.hpp>

#include <openvdb/openvdb.h>

#include <string>

namespace voxfuse {

struct VolumeConfig {
  double voxel_size_m = 0.02;  ///< edge of one voxel [m]
  double truncation_m = 0.06;  ///< SDF values are clamped to +-truncation [m]; 3 voxels by default
  std::string units = "m";     ///< unit of world coordinates, stored in the map's metadata
};

/// TSDF and weight on two OpenVDB float grids with the same topology and transform.
/// Voxel (i, j, k) is centred at world point (i, j, k) * voxel_size. A voxel is active once observed;
/// unobserved space reads as the background (+truncation, weight 0).
/// The SDF is stored in metres, positive in front of the surface (free space), negative behind it.
class Volume {
 public:
  using Grid = openvdb::FloatGrid;

  explicit Volume(const VolumeConfig& config = {});
  /// Wraps existing grids (for example loaded from a file); checks they agree with `config`.
  Volume(const VolumeConfig& config, Grid::Ptr tsdf, Grid::Ptr weight);

  const VolumeConfig& config() const { return config_; }
  double voxel_size_m() const { return config_.voxel_size_m; }
  double truncation_m() const { return config_.truncation_m; }

  Grid& tsdf() { return *tsdf_; }
  const Grid& tsdf() const { return *tsdf_; }
  Grid& weight() { return *weight_; }
  const Grid& weight() const { return *weight_; }
  Grid::Ptr tsdf_ptr() const { return tsdf_; }
  Grid::Ptr weight_ptr() const { return weight_; }

  /// Optional per-voxel colour (RGB in [0, 1]); nullptr until EnableColor().
  openvdb::Vec3fGrid* color() { return color_.get(); }
  const openvdb::Vec3fGrid* color() const { return color_.get(); }
  void EnableColor();

  /// Continuous index coordinates of a world point (voxel centres are integers).
  Eigen::Vector3d WorldToIndex(const Eigen::Vector3d& p_world) const { return p_world / config_.voxel_size_m; }
  Eigen::Vector3d IndexToWorld(const Eigen::Vector3d& ijk) const { return ijk * config_.voxel_size_m; }
  /// Nearest voxel of a world point. Throws voxfuse::Error if the point is not finite or beyond the index range.
  openvdb::Coord WorldToCoord(const Eigen::Vector3d& p_world) const;
  /// True when every coordinate of p_world is finite and maps inside OpenVDB's 32-bit index range.
  bool InIndexRange(const Eigen::Vector3d& p_world) const;

  size_t ActiveVoxelCount() const { return tsdf_->activeVoxelCount(); }
  size_t LeafCount() const { return tsdf_->tree().leafCount(); }
  /// Bytes held by the grids (TSDF + weight + colour).
  size_t MemoryBytes() const;
  bool empty() const { return tsdf_->tree().empty(); }
  /// World-space box around the active voxels; min > max when empty.
  Eigen::AlignedBox3d BoundingBoxWorld() const;

  /// Deactivates (forgets) voxels observed with weight below `min_weight` and prunes empty leaves.
  void PruneBelowWeight(float min_weight);

 private:
  VolumeConfig config_;
  Grid::Ptr tsdf_;
  Grid::Ptr weight_;
  openvdb::Vec3fGrid::Ptr color_;
};

/// Trilinear sample of the SDF at a world point.
struct SdfSample {
  float sdf_m = 0.0f;          ///< interpolated signed distance [m]
  Eigen::Vector3f gradient;    ///< analytic gradient of the trilinear interpolant [1] (d sdf / d world)
  float weight = 0.0f;         ///< smallest weight of the 8 surrounding voxels
};

/// Samples a volume; holds OpenVDB accessors, so make one per thread (cheap) and do not share it.
class SdfSampler {
 public:
  explicit SdfSampler(const Volume& volume);
  /// Value and gradient, or nullopt when the point is not finite, out of range, or any of the 8 surrounding
  /// voxels is unobserved or has weight below `min_weight`.
  std::optional<SdfSample> Sample(const Eigen::Vector3d& p_world, float min_weight = 0.0f) const;

 private:
  const Volume& volume_;
  mutable Volume::Grid::ConstAccessor tsdf_;
  mutable Volume::Grid::ConstAccessor weight_;
  double inv_voxel_;
};

}  // namespace voxfuse
