#include <voxfuse/fusion/integrate_depth.hpp>

#include <voxfuse/core/error.hpp>

#include <cmath>
#include <string>

#include "common.hpp"
#include "depth_leaves.hpp"
#include "lanes.hpp"

namespace voxfuse {
namespace {

using fusion_detail::kLeafDim;

/// Everything the per-leaf kernel needs, in float for speed.
struct DepthKernel {
  const float* depth = nullptr;
  const std::uint8_t* rgb = nullptr;
  const float* pixel_weight = nullptr;  // optional per-pixel factor
  int width = 0, height = 0;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  float min_depth = 0, max_depth = 0, trunc = 0, max_weight = 0;
  Weighting weighting = Weighting::kConstant;
  Eigen::Matrix3f R_cw_vs;  // rotation world->camera times voxel size: camera-frame step per index step
  Eigen::Vector3d t_cw;
  Eigen::Matrix3d R_cw;
  double voxel = 0;
  VoxelCodec codec{1.0};
  float inv_sdf_step_m = 1.0f;  // as VoxelCodec computes it: 32767 / truncation, rounded once

  bool use_avx2 = false;  // this CPU runs the 8-lane kernel

  /// Updates every voxel of leaf slot i that the image observes; returns the number of updates.
  size_t Run(fusion_detail::LeafBatch& batch, size_t i) const {
#if defined(VOXFUSE_AVX2_KERNELS)
    if (use_avx2) return RunAvx2(batch, i);
#endif
    return RunLanes<fusion_detail::Lanes4>(batch, i);
  }

#if defined(VOXFUSE_AVX2_KERNELS)
  __attribute__((target("avx2"))) size_t RunAvx2(fusion_detail::LeafBatch& batch, size_t i) const {
    return RunLanes<fusion_detail::Lanes8>(batch, i);
  }
#endif

  /// The kernel for one lane width L (lanes.hpp): a leaf row (8 voxels along z, contiguous in the leaf buffer
  /// and one byte of its value mask) in 8 / L::kCount steps, all lanes at once: projection, band test, the
  /// running average and its encoding, as UpdateVoxel computes them; only the depth, pixel-weight and colour
  /// lookups are per voxel. Kernel fields are copied to locals so that the stores into the leaf buffers cannot
  /// force them to be reloaded. Always inlined, so it takes the instruction set of its caller.
  template <class L>
  inline __attribute__((always_inline)) size_t RunLanes(fusion_detail::LeafBatch& batch, size_t i) const {
    using V = typename L::Float;
    using VI = typename L::Int;
    using VU = typename L::Uint;
    using fusion_detail::Max;
    using fusion_detail::Min;
    using fusion_detail::Select;
    constexpr int kN = L::kCount, kSteps = kLeafDim / kN;
    const openvdb::Coord& o = batch.origin(i);
    const Eigen::Vector3f base = (R_cw * (Eigen::Vector3d(o.x(), o.y(), o.z()) * voxel) + t_cw).cast<float>();
    const float ax[3] = {R_cw_vs(0, 0), R_cw_vs(1, 0), R_cw_vs(2, 0)};
    const float ay[3] = {R_cw_vs(0, 1), R_cw_vs(1, 1), R_cw_vs(2, 1)};
    const float az[3] = {R_cw_vs(0, 2), R_cw_vs(1, 2), R_cw_vs(2, 2)};
    V step[kSteps][3];  // z * az for the lanes of each step
    VI lane_bit;
    for (int l = 0; l < kN; ++l) lane_bit[l] = 1 << l;
    for (int h = 0; h < kSteps; ++h) {
      V z;
      for (int l = 0; l < kN; ++l) z[l] = static_cast<float>(h * kN + l);
      for (int c = 0; c < 3; ++c) step[h][c] = z * az[c];
    }
    const float* const dimg = depth;
    const std::uint8_t* const rgb_img = rgb;
    const float* const pw = pixel_weight;
    const V kfx = V{} + fx, kfy = V{} + fy, kcx = V{} + (cx + 0.5f), kcy = V{} + (cy + 0.5f);
    const V w_f = V{} + static_cast<float>(width), h_f = V{} + static_cast<float>(height);
    const VI w_i = VI{} + width;
    const V dmin = V{} + min_depth, dmax = V{} + max_depth, tr = V{} + trunc, neg_tr = V{} - trunc;
    const V wmax = V{} + max_weight, zero = V{}, one = V{} + 1.0f;
    const bool linear = weighting == Weighting::kLinearDropoff;
    const V sdf_step = V{} + codec.sdf_step_m(), inv_sdf_step = V{} + inv_sdf_step_m;
    const V weight_step = V{} + VoxelCodec::kWeightStep, inv_weight_step = V{} + 1.0f / VoxelCodec::kWeightStep;
    const unsigned lane_mask = (1u << kN) - 1u;
    fusion_detail::LeafView view;
    bool have_leaf = false;
    size_t updates = 0;
    for (int x = 0; x < kLeafDim; ++x) {
      for (int y = 0; y < kLeafDim; ++y) {
        const float rx = base.x() + x * ax[0] + y * ay[0];
        const float ry = base.y() + x * ax[1] + y * ay[1];
        const float rz = base.z() + x * ax[2] + y * ay[2];
        for (int h = 0; h < kSteps; ++h) {
          const V px = rx + step[h][0], py = ry + step[h][1], pz = rz + step[h][2];
          // Lanes behind the camera may divide by ~0: their uf / vf are unused (`in` requires `front`).
          const VI front = pz > 1e-4f;
          const V inv_z = 1.0f / pz;
          const V uf = kfx * px * inv_z + kcx, vf = kfy * py * inv_z + kcy;
          const VI in = front & (uf >= zero) & (vf >= zero) & (uf < w_f) & (vf < h_f);
          if (!fusion_detail::Bits(in)) continue;
          const VI pix = w_i * __builtin_convertvector(Select(in, vf, zero), VI) +
                         __builtin_convertvector(Select(in, uf, zero), VI);  // 0 outside the image
          V d;
          for (int l = 0; l < kN; ++l) d[l] = dimg[pix[l]];
          const V dz = d - pz;
          // Along-ray sdf = dz * |p| / z with |p| / z >= 1: dz < -truncation is occluded whatever |p|.
          const VI far = dz > tr;
          const V near_sdf = dz * fusion_detail::Sqrt(px * px + py * py + pz * pz) / pz;
          // Free space (far) is only cleared from min_depth on; the `d` tests also reject 0, NaN and Inf.
          VI ok = in & (d >= dmin) & (d <= dmax) & (dz >= neg_tr) & ~(far & (pz < dmin)) &
                  (far | (near_sdf >= neg_tr));
          const V sdf = Select(far, tr, Min(near_sdf, tr));
          V w = one;
          if (linear) w = Select(sdf >= zero, one, one + sdf / tr);
          if (pw) {
            V f;
            for (int l = 0; l < kN; ++l) f[l] = pw[pix[l]];
            w *= f;
          }
          if (linear || pw) ok &= w > zero;
          const unsigned ok_bits = fusion_detail::Bits(ok);
          if (!ok_bits) continue;
          if (!have_leaf) view = fusion_detail::MakeView(batch.Acquire(i)), have_leaf = true;
          // The running average: lanes not updated get finite stand-ins and keep their stored value.
          const int offset = (x << 6) | (y << 3) | (h * kN);
          std::uint64_t& mask_word = view.mask->getWord<std::uint64_t>(static_cast<openvdb::Index>(x));
          const int shift = (y << 3) | (h * kN);
          const VI observed = ((VI{} + static_cast<std::int32_t>((mask_word >> shift) & lane_mask)) & lane_bit) != 0;
          const VI old = fusion_detail::Load<VI>(view.value + offset);
          const V w_old = Select(observed, __builtin_convertvector(old & 0xffff, V) * weight_step, zero);
          const V d_old = Select(observed, __builtin_convertvector(old >> 16, V) * sdf_step, zero);
          const V w_new = Select(ok, w, one);
          const V w_sum = w_old + w_new;
          const V mean = (d_old * w_old + Select(ok, sdf, zero) * w_new) / w_sum;
          // VoxelCodec::Pack, lane-wise: clamp, round half away from zero, 16 + 16 bits.
          const V q = Min(Max(mean * inv_sdf_step, V{} - 32767.0f), V{} + 32767.0f);
          const V wq = Min(Max(Min(w_sum, wmax) * inv_weight_step, zero), V{} + 65535.0f);
          const VU qi = (VU)__builtin_convertvector(q + Select(q < 0.0f, V{} - 0.5f, V{} + 0.5f), VI);
          const VU wi = (VU)__builtin_convertvector(wq + 0.5f, VI);
          fusion_detail::Store(view.value + offset, Select(ok, (VI)((qi << 16) | wi), old));
          mask_word |= static_cast<std::uint64_t>(ok_bits) << shift;
          updates += fusion_detail::Count8(ok_bits);
          if (view.color && rgb_img) {
            for (int l = 0; l < kN; ++l) {
              if (!(ok_bits >> l & 1u)) continue;
              const std::uint8_t* c = rgb_img + static_cast<size_t>(pix[l]) * 3;
              const openvdb::Vec3f c_new(c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f);
              openvdb::Vec3f& c_ref = view.color[offset + l];
              const openvdb::Vec3f c_old = observed[l] ? c_ref : openvdb::Vec3f(0.0f);
              c_ref = (c_old * w_old[l] + c_new * w_new[l]) / w_sum[l];
            }
          }
        }
      }
    }
    if (have_leaf) fusion_detail::SyncMasks(view);
    return updates;
  }
};

void Validate(const Volume& volume, const DepthImage& depth, const PinholeCamera& camera, const Pose& T_world_camera,
              const DepthIntegrationConfig& config, const RgbImage* color, const Image<float>* pixel_weight) {
  const std::string fn = "IntegrateDepth";
  fusion_detail::ValidateCommon(fn, volume, T_world_camera, config.min_depth_m, config.max_depth_m, config.max_weight,
                                config.num_threads, "depth");
  Require(camera.width > 0 && camera.height > 0 && std::isfinite(camera.fx) && std::isfinite(camera.fy) &&
              camera.fx > 0 && camera.fy > 0 && std::isfinite(camera.cx) && std::isfinite(camera.cy),
          fn + ": invalid camera (need positive size and focal lengths, finite principal point)");
  for (int ax = 0; ax < 3; ++ax)
    Require(config.box_min_m[ax] <= config.box_max_m[ax],  // also false for NaN
            fn + ": need box_min_m <= box_max_m on every axis, got " + std::to_string(config.box_min_m[ax]) +
                " and " + std::to_string(config.box_max_m[ax]) + " on " + "xyz"[ax]);
  Require(depth.width == camera.width && depth.height == camera.height &&
              depth.data.size() == static_cast<size_t>(depth.width) * depth.height,
          fn + ": depth image is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
              " but the camera is " + std::to_string(camera.width) + "x" + std::to_string(camera.height));
  if (color)
    Require(color->width == camera.width && color->height == camera.height &&
                color->data.size() == static_cast<size_t>(color->width) * color->height * 3,
            fn + ": colour image is " + std::to_string(color->width) + "x" + std::to_string(color->height) +
                " but the camera is " + std::to_string(camera.width) + "x" + std::to_string(camera.height));
  if (pixel_weight) {
    Require(pixel_weight->width == camera.width && pixel_weight->height == camera.height &&
                pixel_weight->data.size() == static_cast<size_t>(camera.width) * camera.height,
            fn + ": pixel weight image is " + std::to_string(pixel_weight->width) + "x" +
                std::to_string(pixel_weight->height) + " but the camera is " + std::to_string(camera.width) + "x" +
                std::to_string(camera.height));
    for (float w : pixel_weight->data)
      if (!(std::isfinite(w) && w >= 0.0f))  // message built only on failure: this runs once per pixel
        throw Error(fn + ": pixel weights must be finite and >= 0, got " + std::to_string(w));
  }
}

}  // namespace

IntegrationStats IntegrateDepth(Volume& volume, const DepthImage& depth_m, const PinholeCamera& camera,
                                const Pose& T_world_camera, const DepthIntegrationConfig& config,
                                const RgbImage* color, const Image<float>* pixel_weight) {
  Validate(volume, depth_m, camera, T_world_camera, config, color, pixel_weight);
  const int threads = fusion_detail::ThreadCount(config.num_threads);
  fusion_detail::DepthBand band{volume.voxel_size_m(), volume.truncation_m(), config.min_depth_m, config.max_depth_m,
                                config.space_carving, config.box_min_m, config.box_max_m};
  // Read-only up to here: a thrown error leaves the volume untouched.
  fusion_detail::DepthLeaves leaves = fusion_detail::CollectDepthLeaves(depth_m, camera, T_world_camera, band, threads);
  IntegrationStats stats;
  stats.points = leaves.valid_pixels;
  if (leaves.origins.empty()) return stats;

  if (color) volume.EnableColor();
  fusion_detail::LeafBatch batch(volume, std::move(leaves.origins), color != nullptr);
  DepthKernel k;
  k.depth = depth_m.data.data();
  k.rgb = color ? color->data.data() : nullptr;
  k.pixel_weight = pixel_weight ? pixel_weight->data.data() : nullptr;
  k.width = camera.width, k.height = camera.height;
  k.fx = static_cast<float>(camera.fx), k.fy = static_cast<float>(camera.fy);
  k.cx = static_cast<float>(camera.cx), k.cy = static_cast<float>(camera.cy);
  k.min_depth = static_cast<float>(config.min_depth_m), k.max_depth = static_cast<float>(config.max_depth_m);
  k.trunc = static_cast<float>(volume.truncation_m()), k.max_weight = config.max_weight;
  k.weighting = config.weighting;
  k.R_cw = T_world_camera.linear().transpose();
  k.t_cw = -(k.R_cw * T_world_camera.translation());
  k.voxel = volume.voxel_size_m();
  k.codec = volume.codec();
  k.use_avx2 = fusion_detail::UseAvx2();
  k.inv_sdf_step_m = static_cast<float>(32767.0 / volume.truncation_m());
  k.R_cw_vs = (k.R_cw * k.voxel).cast<float>();

  fusion_detail::UpdateLeaves(batch, k, threads, stats);
  return stats;
}

}  // namespace voxfuse
