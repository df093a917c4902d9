// Internal: parameter checks and the per-voxel running-average update shared by the integrators.
#pragma once

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>
#include <voxfuse/core/volume.hpp>
#include <voxfuse/fusion/integration_config.hpp>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "leaf_batch.hpp"

namespace voxfuse::fusion_detail {

/// Index coordinates beyond this magnitude are refused, leaving headroom below OpenVDB's 32-bit limit
/// for leaf arithmetic.
constexpr double kMaxIndex = 1073741824.0;  // 2^30

using voxfuse::ThreadCount;

inline bool InRange(const Eigen::Vector3d& p_world, double inv_voxel) {
  const Eigen::Vector3d ijk = p_world * inv_voxel;
  return ijk.allFinite() && ijk.cwiseAbs().maxCoeff() < kMaxIndex;
}

/// Checks the volume, the pose (finite, rotation orthonormal) and the shared config fields.
inline void ValidateCommon(const std::string& fn, const Volume& volume, const Pose& T_world_sensor, double min_m,
                           double max_m, float max_weight, int num_threads, const char* range) {
  const double vs = volume.voxel_size_m(), trunc = volume.truncation_m();
  Require(std::isfinite(vs) && vs > 0.0, fn + ": voxel_size_m must be positive, got " + std::to_string(vs));
  Require(std::isfinite(trunc) && trunc > 0.0, fn + ": truncation_m must be positive, got " + std::to_string(trunc));
  Require(std::isfinite(min_m) && std::isfinite(max_m) && min_m >= 0.0 && min_m < max_m,
          fn + ": need 0 <= min_" + range + "_m < max_" + range + "_m, got " + std::to_string(min_m) + " and " +
              std::to_string(max_m));
  Require(std::isfinite(max_weight) && max_weight > 0.0f && max_weight <= VoxelCodec::kMaxWeight,
          fn + ": max_weight must be in (0, " + std::to_string(VoxelCodec::kMaxWeight) + "], got " +
              std::to_string(max_weight));
  Require(num_threads >= 0, fn + ": num_threads must be >= 0 (0 = default), got " + std::to_string(num_threads));
  const Eigen::Matrix3d R = T_world_sensor.linear();
  Require(T_world_sensor.matrix().allFinite(), fn + ": pose has non-finite entries");
  Require((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-3 && R.determinant() > 0.0,
          fn + ": pose rotation is not orthonormal");
  Require(InRange(T_world_sensor.translation(), 1.0 / vs), fn + ": sensor position is beyond the volume's index range");
}

/// Observation weight of one sample (0 = skip) for sdf already clamped above at +truncation.
inline float SampleWeight(Weighting weighting, float sdf, float trunc) {
  if (weighting == Weighting::kConstant || sdf >= 0.0f) return 1.0f;
  return 1.0f + sdf / trunc;  // linear drop-off: 1 at the surface, 0 at -truncation
}

/// Raw buffer and mask of one packed leaf (and its colour leaf), fetched once per leaf.
struct LeafView {
  std::int32_t* value = nullptr;
  PackedLeaf::NodeMaskType* mask = nullptr;
  openvdb::Vec3f* color = nullptr;
  ColorLeaf::NodeMaskType* color_mask = nullptr;
};

inline LeafView MakeView(const LeafRefs& refs) {
  LeafView view;
  view.value = refs.leaf->buffer().data();
  view.mask = &refs.leaf->getValueMask();
  if (refs.color) {
    view.color = refs.color->buffer().data();
    view.color_mask = &refs.color->getValueMask();
  }
  return view;
}

/// Weighted running average of one voxel: D <- (D W + d w) / (W + w), W <- min(W + w, max_weight).
/// Inactive voxels count as unobserved (W = 0) whatever value they hold. `rgb` may be null.
inline __attribute__((always_inline)) void UpdateVoxel(const LeafView& leaf, const VoxelCodec& codec, openvdb::Index offset, float sdf, float w,
                        float max_weight, const float* rgb) {
  const bool observed = leaf.mask->isOn(offset);
  const std::int32_t packed = leaf.value[offset];
  const float w_old = observed ? VoxelCodec::Weight(packed) : 0.0f;
  const float d_old = observed ? codec.Sdf(packed) : 0.0f;
  const float w_sum = w_old + w;
  leaf.value[offset] = codec.Pack((d_old * w_old + sdf * w) / w_sum, std::min(w_sum, max_weight));
  leaf.mask->setOn(offset);  // the colour mask is synchronised once per leaf: SyncMasks()
  if (leaf.color && rgb) {
    const openvdb::Vec3f c_old = observed ? leaf.color[offset] : openvdb::Vec3f(0.0f);
    leaf.color[offset] = (c_old * w_old + openvdb::Vec3f(rgb[0], rgb[1], rgb[2]) * w) / w_sum;
  }
}

/// Gives the colour leaf the packed leaf's topology after a batch of UpdateVoxel calls.
inline void SyncMasks(const LeafView& leaf) {
  if (leaf.color_mask) *leaf.color_mask = *leaf.mask;
}

}  // namespace voxfuse::fusion_detail
