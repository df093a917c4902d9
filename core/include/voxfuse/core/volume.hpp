// The heart of voxfuse: a sparse truncated signed distance volume on one compact OpenVDB grid.
#pragma once

#include <voxfuse/core/types.hpp>

#include <openvdb/openvdb.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>

namespace voxfuse {

struct VolumeConfig {
  double voxel_size_m = 0.02;  ///< edge of one voxel [m]
  double truncation_m = 0.06;  ///< SDF values are clamped to +-truncation [m]; 3 voxels by default
  std::string units = "m";     ///< unit of world coordinates, stored in the map's metadata
};

/// How one voxel's 32-bit grid value packs its signed distance and its weight: the high 16 bits hold the
/// distance as a signed integer in steps of truncation / 32767 (so +-truncation is exact), the low 16 bits the
/// weight as an unsigned integer in steps of 1/64 (weights 0 to kMaxWeight; integer weights are exact).
class VoxelCodec {
 public:
  static constexpr float kWeightStep = 1.0f / 64.0f;
  static constexpr float kMaxWeight = 65535.0f * kWeightStep;  ///< 1023.98

  explicit VoxelCodec(double truncation_m)
      : sdf_step_(static_cast<float>(truncation_m / 32767.0)),
        inv_sdf_step_(static_cast<float>(32767.0 / truncation_m)) {}

  /// Signed distance [m] of a packed value.
  float Sdf(std::int32_t v) const {
    return static_cast<float>(static_cast<std::int16_t>(static_cast<std::uint32_t>(v) >> 16)) * sdf_step_;
  }
  /// Weight of a packed value (0 = never observed).
  static float Weight(std::int32_t v) {
    return static_cast<float>(static_cast<std::uint32_t>(v) & 0xffffu) * kWeightStep;
  }
  /// Packs sdf_m (clamped to +-truncation) and weight (clamped to [0, kMaxWeight]), each rounded to nearest.
  std::int32_t Pack(float sdf_m, float weight) const {
    // std::min/max (not fmin/fmax, which are library calls without -ffinite-math-only): inputs are finite.
    const float q = std::min(std::max(sdf_m * inv_sdf_step_, -32767.0f), 32767.0f);
    const float w = std::min(std::max(weight * (1.0f / kWeightStep), 0.0f), 65535.0f);
    const auto qi = static_cast<std::int32_t>(q + std::copysign(0.5f, q));
    const auto wi = static_cast<std::uint32_t>(w + 0.5f);
    return static_cast<std::int32_t>((static_cast<std::uint32_t>(static_cast<std::uint16_t>(qi)) << 16) | wi);
  }
  /// Distance step [m]: the largest rounding error of a stored distance is half of it.
  float sdf_step_m() const { return sdf_step_; }

 private:
  float sdf_step_, inv_sdf_step_;
};

/// One voxel, decoded.
struct VoxelValue {
  float sdf_m = 0.0f;   ///< signed distance [m], in [-truncation, +truncation]
  float weight = 0.0f;  ///< accumulated observation weight
};

/// TSDF and weight in one OpenVDB grid of packed 32-bit values (VoxelCodec), so every update walks one tree
/// and an active voxel costs 4 bytes of leaf storage. Voxel (i, j, k) is centred at world point (i, j, k) *
/// voxel_size. A voxel is active once observed; unobserved space reads as the background (+truncation,
/// weight 0). The SDF is positive in front of the surface (free space), negative behind it.
class Volume {
 public:
  using Grid = openvdb::Int32Grid;
  using Leaf = Grid::TreeType::LeafNodeType;

  explicit Volume(const VolumeConfig& config = {});
  /// Wraps an existing packed grid (for example loaded from a file; renamed "tsdf_weight"); checks it agrees
  /// with `config`.
  Volume(const VolumeConfig& config, Grid::Ptr grid);

  const VolumeConfig& config() const { return config_; }
  double voxel_size_m() const { return config_.voxel_size_m; }
  double truncation_m() const { return config_.truncation_m; }
  const VoxelCodec& codec() const { return codec_; }

  /// The packed grid. Writers (fusion) keep the topology rule: active voxels are the observed ones.
  Grid& grid() { return *grid_; }
  const Grid& grid() const { return *grid_; }
  Grid::ConstPtr grid_ptr() const { return grid_; }

  /// Optional per-voxel colour (RGB in [0, 1]) with the grid's topology; nullptr until EnableColor().
  openvdb::Vec3fGrid* color() { return color_.get(); }
  const openvdb::Vec3fGrid* color() const { return color_.get(); }
  openvdb::Vec3fGrid::ConstPtr color_ptr() const { return color_; }
  void EnableColor();
  /// Adopts a colour grid (e.g. loaded from a file; renamed "color"); it must have the volume's transform.
  void SetColor(openvdb::Vec3fGrid::Ptr color);

  /// Decoded value of one voxel, or nullopt when it is unobserved. One tree walk per call: for tools and
  /// tests; hot loops decode leaf buffers with codec().
  std::optional<VoxelValue> GetVoxel(const openvdb::Coord& ijk) const;
  /// Sets one voxel (activating it); sdf_m is clamped to +-truncation. For tools and tests, like GetVoxel.
  void SetVoxel(const openvdb::Coord& ijk, float sdf_m, float weight);

  /// Continuous index coordinates of a world point (voxel centres are integers).
  Eigen::Vector3d WorldToIndex(const Eigen::Vector3d& p_world) const { return p_world / config_.voxel_size_m; }
  Eigen::Vector3d IndexToWorld(const Eigen::Vector3d& ijk) const { return ijk * config_.voxel_size_m; }
  /// Nearest voxel of a world point. Throws voxfuse::Error if the point is not finite or beyond the index range.
  openvdb::Coord WorldToCoord(const Eigen::Vector3d& p_world) const;
  /// True when every coordinate of p_world is finite and maps inside OpenVDB's 32-bit index range.
  bool InIndexRange(const Eigen::Vector3d& p_world) const;

  size_t ActiveVoxelCount() const { return grid_->activeVoxelCount(); }
  size_t LeafCount() const { return grid_->tree().leafCount(); }
  /// Bytes held by the grids (packed TSDF + weight, and colour when enabled).
  size_t MemoryBytes() const;
  bool empty() const { return grid_->tree().empty(); }
  /// World-space box around the active voxels; min > max when empty.
  Eigen::AlignedBox3d BoundingBoxWorld() const;

  /// Deactivates (forgets) voxels observed with weight below `min_weight` and prunes empty leaves.
  void PruneBelowWeight(float min_weight);

  /// The SDF alone as a float grid with the volume's topology and transform (background +truncation), for
  /// OpenVDB tools that need a scalar grid (polygonising, exporting). Built in parallel; costs 4 B per voxel.
  openvdb::FloatGrid::Ptr SdfFloatGrid() const;

 private:
  VolumeConfig config_;
  VoxelCodec codec_;
  Grid::Ptr grid_;
  openvdb::Vec3fGrid::Ptr color_;
};

/// Trilinear sample of the SDF at a world point.
struct SdfSample {
  float sdf_m = 0.0f;        ///< interpolated signed distance [m]
  Eigen::Vector3f gradient;  ///< analytic gradient of the trilinear interpolant [1] (d sdf / d world)
  float weight = 0.0f;       ///< smallest weight of the 8 surrounding voxels
};

/// Samples a volume; holds an OpenVDB accessor, so make one per thread (cheap) and do not share it.
class SdfSampler {
 public:
  explicit SdfSampler(const Volume& volume);
  /// Value and gradient, or nullopt when the point is not finite, out of range, or any of the 8 surrounding
  /// voxels is unobserved or has weight below `min_weight`.
  std::optional<SdfSample> Sample(const Eigen::Vector3d& p_world, float min_weight = 0.0f) const;

 private:
  const Volume& volume_;
  mutable Volume::Grid::ConstAccessor acc_;
  VoxelCodec codec_;
  double inv_voxel_;
};

}  // namespace voxfuse
