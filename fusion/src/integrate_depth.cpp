#include <voxfuse/fusion/integrate_depth.hpp>

#include <voxfuse/core/error.hpp>

#include <cmath>
#include <string>

#include "common.hpp"
#include "depth_leaves.hpp"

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

  /// Updates every voxel of leaf slot i that the image observes; returns the number of updates.
  /// Per row of 8 voxels along z: a branch-free projection pass (vectorisable) gives each voxel its pixel
  /// (or -1), then a scalar pass updates the voxels in band. Kernel fields are copied to locals so that the
  /// stores into the leaf buffers cannot force them to be reloaded.
  size_t Run(fusion_detail::LeafBatch& batch, size_t i) const {
    const openvdb::Coord& o = batch.origin(i);
    const Eigen::Vector3f base = (R_cw * (Eigen::Vector3d(o.x(), o.y(), o.z()) * voxel) + t_cw).cast<float>();
    const float ax[3] = {R_cw_vs(0, 0), R_cw_vs(1, 0), R_cw_vs(2, 0)};
    const float ay[3] = {R_cw_vs(0, 1), R_cw_vs(1, 1), R_cw_vs(2, 1)};
    const float az[3] = {R_cw_vs(0, 2), R_cw_vs(1, 2), R_cw_vs(2, 2)};
    const float* const dimg = depth;
    const std::uint8_t* const rgb_img = rgb;
    const float* const pw = pixel_weight;
    const float kfx = fx, kfy = fy, kcx = cx + 0.5f, kcy = cy + 0.5f;
    const float w_f = static_cast<float>(width), h_f = static_cast<float>(height);
    const int w_i = width;
    const float dmin = min_depth, dmax = max_depth, tr = trunc, wmax = max_weight;
    const Weighting weighting_mode = weighting;
    const VoxelCodec kcodec = codec;
    fusion_detail::LeafView view;
    bool have_leaf = false;
    size_t updates = 0;
    alignas(32) float px[kLeafDim], py[kLeafDim], pz[kLeafDim], ok[kLeafDim];
    alignas(32) int pix[kLeafDim];
    for (int x = 0; x < kLeafDim; ++x) {
      for (int y = 0; y < kLeafDim; ++y) {
        const float rx = base.x() + x * ax[0] + y * ay[0];
        const float ry = base.y() + x * ax[1] + y * ay[1];
        const float rz = base.z() + x * ax[2] + y * ay[2];
        bool any = false;
        for (int z = 0; z < kLeafDim; ++z) {
          px[z] = rx + z * az[0], py[z] = ry + z * az[1], pz[z] = rz + z * az[2];
          const float zz = pz[z] > 1e-4f ? pz[z] : 1.0f;
          const float inv_z = 1.0f / zz;
          const float uf = kfx * px[z] * inv_z + kcx, vf = kfy * py[z] * inv_z + kcy;
          const bool in = pz[z] > 1e-4f && uf >= 0.0f && vf >= 0.0f && uf < w_f && vf < h_f;
          ok[z] = in ? 1.0f : 0.0f;
          pix[z] = in ? static_cast<int>(vf) * w_i + static_cast<int>(uf) : 0;
          any |= in;
        }
        if (!any) continue;
        const openvdb::Index row = static_cast<openvdb::Index>((x << 6) | (y << 3));
        for (int z = 0; z < kLeafDim; ++z) {
          if (ok[z] == 0.0f) continue;
          const float d = dimg[pix[z]];
          if (!(d >= dmin && d <= dmax)) continue;  // also rejects 0, NaN, Inf
          const float dz = d - pz[z];
          // Along-ray sdf = dz * |p| / z with |p| / z >= 1: cheap tests before the square root.
          if (dz < -tr) continue;
          float sdf = tr;
          if (dz > tr) {
            if (pz[z] < dmin) continue;  // free space is only cleared from min_depth on
          } else {
            sdf = dz * std::sqrt(px[z] * px[z] + py[z] * py[z] + pz[z] * pz[z]) / pz[z];
            if (sdf < -tr) continue;
            sdf = std::min(sdf, tr);
          }
          const float w = fusion_detail::SampleWeight(weighting_mode, sdf, tr) * (pw ? pw[pix[z]] : 1.0f);
          if (w <= 0.0f) continue;
          if (!have_leaf) view = fusion_detail::MakeView(batch.Acquire(i)), have_leaf = true;
          float rgb_f[3];
          const float* rgb_ptr = nullptr;
          if (rgb_img) {
            const std::uint8_t* c = rgb_img + static_cast<size_t>(pix[z]) * 3;
            rgb_f[0] = c[0] / 255.0f, rgb_f[1] = c[1] / 255.0f, rgb_f[2] = c[2] / 255.0f;
            rgb_ptr = rgb_f;
          }
          fusion_detail::UpdateVoxel(view, kcodec, row | static_cast<openvdb::Index>(z), sdf, w, wmax, rgb_ptr);
          ++updates;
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
                                config.space_carving};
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
  k.R_cw_vs = (k.R_cw * k.voxel).cast<float>();

  fusion_detail::UpdateLeaves(batch, k, threads, stats);
  return stats;
}

}  // namespace voxfuse
