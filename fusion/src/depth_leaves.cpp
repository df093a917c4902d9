#include "depth_leaves.hpp"

#include <voxfuse/core/error.hpp>

#include <algorithm>
#include <array>
#include <cmath>

#include "common.hpp"

namespace voxfuse::fusion_detail {
namespace {

constexpr int kTile = 8;  // pixels per tile edge before splitting

class TileCollector {
 public:
  TileCollector(const DepthImage& depth, const PinholeCamera& camera, const Pose& T_world_camera, const DepthBand& band,
                std::vector<openvdb::Coord>& out)
      : depth_(depth), cam_(camera), T_wc_(T_world_camera), band_(band), out_(out) {
    R_cw_ = T_world_camera.linear().transpose();
    t_cw_ = -(R_cw_ * T_world_camera.translation());
    leaf_m_ = band.voxel_size_m * kLeafDim;
    split_m_ = leaf_m_;
  }

  /// Emits the leaves of the tile with top-left pixel (u0, v0) and edge `size` (clipped to the image).
  void Tile(int u0, int v0, int size) {
    const int u1 = std::min(u0 + size, depth_.width), v1 = std::min(v0 + size, depth_.height);
    float dmin = INFINITY, dmax = -INFINITY;
    for (int v = v0; v < v1; ++v) {
      const float* row = &depth_.data[static_cast<size_t>(v) * depth_.width];
      for (int u = u0; u < u1; ++u) {
        const float d = row[u];
        if (!(d >= band_.min_depth_m && d <= band_.max_depth_m)) continue;
        dmin = std::min(dmin, d);
        dmax = std::max(dmax, d);
      }
    }
    if (!(dmin <= dmax)) return;
    if (size > 1 && dmax - dmin > split_m_) {
      const int h = size / 2;
      Tile(u0, v0, h), Tile(u0 + h, v0, h), Tile(u0, v0 + h, h), Tile(u0 + h, v0 + h, h);
      return;
    }
    const double trunc = band_.truncation_m;
    double z_near = dmin - trunc;
    if (band_.space_carving) z_near = std::min(z_near, band_.min_depth_m);
    z_near = std::max(z_near, 1e-4);
    const double z_far = dmax + trunc;
    // Long slabs (space carving) are cut into chunks so each chunk's bounding box stays tight.
    const double chunk = 2.0 * leaf_m_;
    for (double z = z_near; z < z_far; z += chunk) Slab(u0, v0, u1, v1, z, std::min(z + chunk, z_far));
  }

 private:
  void Slab(int u0, int v0, int u1, int v1, double z0, double z1) {
    // Pixel u covers [u - 0.5, u + 0.5): voxels rounding into the tile have x/z in [a, b], y/z in [c, e].
    // Padded by 0.01 px and 0.1 mm so float rounding in the voxel kernel cannot fall outside the slab.
    const double a = (u0 - 0.51 - cam_.cx) / cam_.fx, b = (u1 - 0.49 - cam_.cx) / cam_.fx;
    const double c = (v0 - 0.51 - cam_.cy) / cam_.fy, e = (v1 - 0.49 - cam_.cy) / cam_.fy;
    z0 -= 1e-4, z1 += 1e-4;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
    for (double z : {z0, z1})
      for (double x : {a, b})
        for (double y : {c, e}) {
          const Eigen::Vector3d p = T_wc_ * Eigen::Vector3d(x * z, y * z, z);
          lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
        }
    // Half-spaces n_c . p_c + off >= 0 in the camera frame, mapped to the world frame.
    const std::array<Eigen::Vector4d, 6> planes_c = {Eigen::Vector4d(1, 0, -a, 0),  Eigen::Vector4d(-1, 0, b, 0),
                                                     Eigen::Vector4d(0, 1, -c, 0),  Eigen::Vector4d(0, -1, e, 0),
                                                     Eigen::Vector4d(0, 0, 1, -z0), Eigen::Vector4d(0, 0, -1, z1)};
    std::array<Eigen::Vector4d, 6> planes_w;
    for (int i = 0; i < 6; ++i) {
      const Eigen::Vector3d n_c = planes_c[i].head<3>();
      planes_w[i].head<3>() = R_cw_.transpose() * n_c;
      planes_w[i][3] = n_c.dot(t_cw_) + planes_c[i][3];
    }
    const double inv_vs = 1.0 / band_.voxel_size_m, vs = band_.voxel_size_m;
    const Eigen::Vector3d lo_i = (lo * inv_vs).array().floor(), hi_i = (hi * inv_vs).array().ceil();
    std::array<int, 3> l0, l1;
    for (int k = 0; k < 3; ++k) {
      l0[k] = FloorDiv8(static_cast<long long>(lo_i[k]));
      l1[k] = FloorDiv8(static_cast<long long>(hi_i[k]));
    }
    const double pad = 1e-3 * vs, span = (kLeafDim - 1) * vs + 2 * pad;  // box of the leaf's voxel centres
    for (int i = l0[0]; i <= l1[0]; ++i)
      for (int j = l0[1]; j <= l1[1]; ++j)
        for (int k = l0[2]; k <= l1[2]; ++k) {
          const Eigen::Vector3d box_lo = Eigen::Vector3d(i, j, k) * leaf_m_ - Eigen::Vector3d::Constant(pad);
          bool outside = false;
          for (const auto& pl : planes_w) {
            // Largest value of the plane function over the box.
            double s = pl[3];
            for (int ax = 0; ax < 3; ++ax) s += pl[ax] * box_lo[ax] + std::max(0.0, pl[ax] * span);
            if (s < 0.0) {
              outside = true;
              break;
            }
          }
          if (!outside) Push(openvdb::Coord(i * kLeafDim, j * kLeafDim, k * kLeafDim));
        }
  }

  void Push(const openvdb::Coord& origin) {
    for (const auto& recent : recent_)
      if (recent == origin) return;
    recent_[next_++ % recent_.size()] = origin;
    out_.push_back(origin);
  }

  const DepthImage& depth_;
  const PinholeCamera& cam_;
  const Pose& T_wc_;
  const DepthBand& band_;
  std::vector<openvdb::Coord>& out_;
  Eigen::Matrix3d R_cw_;
  Eigen::Vector3d t_cw_;
  double leaf_m_ = 0.0, split_m_ = 0.0;
  std::array<openvdb::Coord, 8> recent_{openvdb::Coord::max(), openvdb::Coord::max(), openvdb::Coord::max(),
                                        openvdb::Coord::max(), openvdb::Coord::max(), openvdb::Coord::max(),
                                        openvdb::Coord::max(), openvdb::Coord::max()};
  size_t next_ = 0;
};

}  // namespace

DepthLeaves CollectDepthLeaves(const DepthImage& depth, const PinholeCamera& camera, const Pose& T_world_camera,
                               const DepthBand& band, int num_threads) {
  DepthLeaves result;
  // Pass 1: valid pixels and the farthest valid depth, to check the frustum against the index range.
  size_t valid = 0;
  float far = 0.0f;
  const long long n = static_cast<long long>(depth.data.size());
#pragma omp parallel for num_threads(num_threads) schedule(static) reduction(+ : valid) reduction(max : far)
  for (long long i = 0; i < n; ++i) {
    const float d = depth.data[static_cast<size_t>(i)];
    if (d >= band.min_depth_m && d <= band.max_depth_m) ++valid, far = std::max(far, d);
  }
  result.valid_pixels = valid;
  if (valid == 0) return result;
  const double inv_vs = 1.0 / band.voxel_size_m;
  const double z_far = far + band.truncation_m + band.voxel_size_m * kLeafDim;
  for (double u : {-0.5, camera.width - 0.5})
    for (double v : {-0.5, camera.height - 0.5}) {
      const Eigen::Vector3d p = T_world_camera * (camera.RayDirection(u, v) * z_far);
      Require(InRange(p, inv_vs), "IntegrateDepth: the camera frustum (up to " + std::to_string(z_far) +
                                      " m) reaches beyond the volume's index range");
    }

  // Pass 2: tiles, one row of tiles per iteration; per-thread lists merged in thread order, then sorted.
  const int tile_rows = (depth.height + kTile - 1) / kTile, tile_cols = (depth.width + kTile - 1) / kTile;
  std::vector<std::vector<openvdb::Coord>> per_thread(static_cast<size_t>(num_threads));
#pragma omp parallel num_threads(num_threads)
  {
    auto& out = per_thread[static_cast<size_t>(omp_get_thread_num())];
    TileCollector collector(depth, camera, T_world_camera, band, out);
#pragma omp for schedule(dynamic, 1)
    for (int tr = 0; tr < tile_rows; ++tr)
      for (int tc = 0; tc < tile_cols; ++tc) collector.Tile(tc * kTile, tr * kTile, kTile);
  }
  size_t total = 0;
  for (const auto& v : per_thread) total += v.size();
  result.origins.reserve(total);
  for (const auto& v : per_thread) result.origins.insert(result.origins.end(), v.begin(), v.end());
  std::sort(result.origins.begin(), result.origins.end());
  result.origins.erase(std::unique(result.origins.begin(), result.origins.end()), result.origins.end());
  return result;
}

}  // namespace voxfuse::fusion_detail
