#include <voxfuse/fusion/integrate_scan.hpp>

#include <voxfuse/core/error.hpp>

#include <array>
#include <cmath>
#include <string>

#include "common.hpp"
#include "leaf_index.hpp"

namespace voxfuse {
namespace {

using fusion_detail::kLeafDim;

/// One valid return in index units (voxel = 1), relative to the sensor's voxel `base`.
struct Ray {
  float dir[3];         ///< unit direction
  float inv_dir[3];     ///< 1 / dir (inf for a zero component)
  float range;          ///< sensor-to-point distance [voxels]
  float t0, t1;         ///< the updated band along the ray [voxels]
  std::uint32_t point;  ///< index into the scan (colour lookup)
};

/// floor() as an int without a library call (baseline x86-64 has no rounding instruction).
inline int FloorInt(float x) {
  const int i = static_cast<int>(x);
  return i - (x < static_cast<float>(i) ? 1 : 0);
}
inline int FloorInt(double x) {
  const int i = static_cast<int>(x);
  return i - (x < static_cast<double>(i) ? 1 : 0);
}

/// Visits the unit cells (floor of the coordinates) that the segment a -> b passes, from a's cell to b's,
/// stepping exactly |db - da| cells per axis (Amanatides and Woo, with a fixed step count so rounding cannot
/// loop or overshoot). fn(x, y, z) returns false to stop early.
template <typename Fn>
void ForEachCell(const float a[3], const float b[3], Fn&& fn) {
  int cell[3], end[3], step[3], left = 0;
  float t_max[3], t_delta[3];
  for (int k = 0; k < 3; ++k) {
    cell[k] = FloorInt(a[k]);
    end[k] = FloorInt(b[k]);
    const float d = b[k] - a[k];
    step[k] = end[k] > cell[k] ? 1 : (end[k] < cell[k] ? -1 : 0);
    left += std::abs(end[k] - cell[k]);
    if (step[k] == 0 || d == 0.0f) {
      t_max[k] = INFINITY, t_delta[k] = INFINITY;
    } else {
      t_delta[k] = 1.0f / std::abs(d);
      t_max[k] = (step[k] > 0 ? (cell[k] + 1.0f - a[k]) : (a[k] - cell[k])) * t_delta[k];
    }
  }
  if (!fn(cell[0], cell[1], cell[2])) return;
  for (; left > 0; --left) {
    int k = 0;
    float best = INFINITY;
    for (int j = 0; j < 3; ++j)
      if (cell[j] != end[j] && t_max[j] <= best) best = t_max[j], k = j;
    cell[k] += step[k];
    t_max[k] += t_delta[k];
    if (!fn(cell[0], cell[1], cell[2])) return;
  }
}

/// Clips the parameter interval [t0, t1] of o + t dir to the box [lo, hi]^3; false when it misses.
inline bool ClipToBox(const float o[3], const float dir[3], const float inv_dir[3], float lo, float hi, float& t0,
                      float& t1) {
  for (int k = 0; k < 3; ++k) {
    if (dir[k] == 0.0f) {
      if (o[k] < lo || o[k] > hi) return false;
      continue;
    }
    const float inv = inv_dir[k];
    float a = (lo - o[k]) * inv, b = (hi - o[k]) * inv;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a), t1 = std::min(t1, b);
  }
  return t0 <= t1;
}

struct ScanKernel {
  const std::vector<Ray>* rays = nullptr;
  const std::vector<std::uint32_t>* leaf_start = nullptr;  // per leaf: first entry in ray_of
  const std::vector<std::uint32_t>* ray_of = nullptr;      // rays of each leaf, in ray order
  const std::vector<Eigen::Vector3f>* colors = nullptr;
  openvdb::Coord base;          // the sensor's voxel; ray coordinates are relative to it
  float origin[3] = {0, 0, 0};  // sensor position relative to base [voxels]
  float voxel = 0, trunc = 0, max_weight = 0;
  Weighting weighting = Weighting::kConstant;
  bool space_carving = false;
  VoxelCodec codec{1.0};

  size_t Run(fusion_detail::LeafBatch& batch, size_t leaf) const {
    const openvdb::Coord& lo = batch.origin(leaf);
    // Sensor in leaf-local voxel coordinates: voxel (x, y, z) of the leaf is centred at (x, y, z).
    const float o[3] = {origin[0] + static_cast<float>(base.x() - lo.x()),
                        origin[1] + static_cast<float>(base.y() - lo.y()),
                        origin[2] + static_cast<float>(base.z() - lo.z())};
    fusion_detail::LeafView view = fusion_detail::MakeView(batch.Acquire(leaf));
    const VoxelCodec kcodec = codec;
    const float vs = voxel, tr = trunc, wmax = max_weight;
    const bool carve = space_carving;
    size_t updates = 0;
    auto update = [&](const Ray& ray, int x, int y, int z) {
      // Signed distance along the ray from the voxel centre's projection to the return.
      const float along = (x - o[0]) * ray.dir[0] + (y - o[1]) * ray.dir[1] + (z - o[2]) * ray.dir[2];
      float sdf = (ray.range - along) * vs;
      if (sdf < -tr) return;
      if (sdf > tr) {
        if (!carve) return;  // beyond the band's front: only carving clears free space
        sdf = tr;
      }
      const float w = fusion_detail::SampleWeight(weighting, sdf, tr);
      if (w <= 0.0f) return;
      float rgb[3];
      const float* rgb_ptr = nullptr;
      if (colors) {
        const Eigen::Vector3f& c = (*colors)[ray.point];
        rgb[0] = c.x(), rgb[1] = c.y(), rgb[2] = c.z();
        rgb_ptr = rgb;
      }
      fusion_detail::UpdateVoxel(view, kcodec, static_cast<openvdb::Index>((x << 6) | (y << 3) | z), sdf, w, wmax,
                                 rgb_ptr);
      ++updates;
    };
    const std::uint32_t begin = (*leaf_start)[leaf], end = (*leaf_start)[leaf + 1];
    for (std::uint32_t q = begin; q < end; ++q) {
      const Ray& ray = (*rays)[(*ray_of)[q]];
      // The band's voxels inside this leaf: DDA over cells shifted by half a voxel so cell == voxel.
      const float e[3] = {o[0] + ray.range * ray.dir[0], o[1] + ray.range * ray.dir[1], o[2] + ray.range * ray.dir[2]};
      float ta = ray.t0, tb = ray.t1;
      std::array<openvdb::Index, 32> near_end;  // band voxels close to the return, to skip among the corners
      int n_near = 0;
      if (ClipToBox(o, ray.dir, ray.inv_dir, -0.5f, kLeafDim - 0.5f, ta, tb)) {
        float a[3], b[3];
        for (int k = 0; k < 3; ++k) {
          a[k] = std::clamp(o[k] + ta * ray.dir[k] + 0.5f, 0.0f, kLeafDim - 1e-3f);
          b[k] = std::clamp(o[k] + tb * ray.dir[k] + 0.5f, 0.0f, kLeafDim - 1e-3f);
        }
        ForEachCell(a, b, [&](int x, int y, int z) {
          update(ray, x, y, z);
          const float dx = x - e[0], dy = y - e[1], dz = z - e[2];
          if (n_near < static_cast<int>(near_end.size()) && dx * dx + dy * dy + dz * dz <= 3.0f)
            near_end[n_near++] = static_cast<openvdb::Index>((x << 6) | (y << 3) | z);
          return true;
        });
      }
      // The 8 voxels the SDF at the return is interpolated from, so every return is observed by its cell.
      const int ex = FloorInt(e[0]), ey = FloorInt(e[1]), ez = FloorInt(e[2]);
      for (int c = 0; c < 8; ++c) {
        const int x = ex + (c & 1), y = ey + ((c >> 1) & 1), z = ez + ((c >> 2) & 1);
        if (x < 0 || y < 0 || z < 0 || x >= kLeafDim || y >= kLeafDim || z >= kLeafDim) continue;
        const auto off = static_cast<openvdb::Index>((x << 6) | (y << 3) | z);
        bool seen = false;
        for (int i = 0; i < n_near && !seen; ++i) seen = near_end[i] == off;
        if (!seen) update(ray, x, y, z);
      }
    }
    fusion_detail::SyncMasks(view);
    return updates;
  }
};

void Validate(const std::string& fn, const Volume& volume, const PointCloud& points, const Pose& T_world_sensor,
              const ScanIntegrationConfig& config) {
  fusion_detail::ValidateCommon(fn, volume, T_world_sensor, config.min_range_m, config.max_range_m, config.max_weight,
                                config.num_threads, "range");
  Require(points.size() < (1ull << 31), fn + ": too many points in one scan");
  Require(!config.integrate_color || points.colors.size() == points.size(),
          fn + ": integrate_color needs one colour per point, got " + std::to_string(points.colors.size()) + " for " +
              std::to_string(points.size()) + " points");
}

}  // namespace

IntegrationStats IntegrateScan(Volume& volume, const PointCloud& points_sensor, const Pose& T_world_sensor,
                               const ScanIntegrationConfig& config) {
  const std::string fn = "IntegrateScan";
  Validate(fn, volume, points_sensor, T_world_sensor, config);
  const int threads = fusion_detail::ThreadCount(config.num_threads);
  const double vs = volume.voxel_size_m(), inv_vs = 1.0 / vs;
  const double trunc_vox = volume.truncation_m() * inv_vs;
  const Eigen::Vector3d o_idx = T_world_sensor.translation() * inv_vs;
  const openvdb::Coord base(FloorInt(o_idx.x()), FloorInt(o_idx.y()), FloorInt(o_idx.z()));
  const Eigen::Vector3d o_rel = o_idx - Eigen::Vector3d(base.x(), base.y(), base.z());
  const Eigen::Matrix3d R = T_world_sensor.linear();
  const double t_start_carve = config.min_range_m * inv_vs;

  // Everything a ray may touch (band, corners, leaf rounding) must stay inside the index range: checked before
  // any leaf coordinate is computed.
  const long long n_points = static_cast<long long>(points_sensor.size());
  double far = 0.0;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(max : far)
  for (long long i = 0; i < n_points; ++i) {
    const Eigen::Vector3d& p = points_sensor.points[static_cast<size_t>(i)];
    if (!p.allFinite()) continue;
    const double r = p.norm();
    if (r > 0.0 && r >= config.min_range_m && r <= config.max_range_m) far = std::max(far, r);
  }
  {
    const double reach = far + volume.truncation_m() + 2.0 * kLeafDim * vs;
    const Eigen::Vector3d o = T_world_sensor.translation();
    Require(fusion_detail::InRange(o + Eigen::Vector3d::Constant(reach), inv_vs) &&
                fusion_detail::InRange(o - Eigen::Vector3d::Constant(reach), inv_vs),
            fn + ": the scan (up to " + std::to_string(reach) +
                " m from the sensor) reaches beyond the volume's index range");
  }

  // Pass 1 (parallel, contiguous blocks in point order): rays, and (leaf, ray) pairs for every leaf a ray's
  // band or the 8 corner voxels of its return reach.
  struct Pair {
    openvdb::Coord leaf;
    std::uint32_t ray;  // index into the thread's rays
  };
  const long long n = static_cast<long long>(points_sensor.size());
  std::vector<std::vector<Ray>> rays_of(static_cast<size_t>(threads));
  std::vector<std::vector<Pair>> pairs_of(static_cast<size_t>(threads));
  // Leaf coordinates relative to the sensor's leaf keep the floats small.
  const int bl[3] = {fusion_detail::FloorDiv8(base.x()) * kLeafDim, fusion_detail::FloorDiv8(base.y()) * kLeafDim,
                     fusion_detail::FloorDiv8(base.z()) * kLeafDim};
#pragma omp parallel num_threads(threads)
  {
    const auto me = static_cast<size_t>(omp_get_thread_num());
    auto& rays = rays_of[me];
    auto& pairs = pairs_of[me];
#pragma omp for schedule(static)
    for (long long i = 0; i < n; ++i) {
      const Eigen::Vector3d& p = points_sensor.points[static_cast<size_t>(i)];
      if (!p.allFinite()) continue;
      const double r = p.norm();
      if (!(r > 0.0 && r >= config.min_range_m && r <= config.max_range_m)) continue;  // r = 0: no direction
      const Eigen::Vector3d dir = R * (p / r);
      Ray ray;
      for (int k = 0; k < 3; ++k) {
        ray.dir[k] = static_cast<float>(dir[k]);
        ray.inv_dir[k] = 1.0f / ray.dir[k];
      }
      ray.range = static_cast<float>(r * inv_vs);
      ray.t0 = static_cast<float>(config.space_carving ? t_start_carve : std::max(0.0, r * inv_vs - trunc_vox));
      ray.t1 = static_cast<float>(r * inv_vs + trunc_vox);
      ray.point = static_cast<std::uint32_t>(i);
      const auto id = static_cast<std::uint32_t>(rays.size());
      rays.push_back(ray);

      float a[3], b[3];
      int corner[3];
      for (int k = 0; k < 3; ++k) {
        const double o_k = o_rel[k] + (base[k] - bl[k]);  // sensor relative to bl [voxels]
        a[k] = static_cast<float>((o_k + ray.t0 * dir[k] + 0.5) / kLeafDim);
        b[k] = static_cast<float>((o_k + ray.t1 * dir[k] + 0.5) / kLeafDim);
        corner[k] = FloorInt(o_k + r * inv_vs * dir[k]);
      }
      const size_t first = pairs.size();
      // A straight segment never revisits a cell: the band's leaves are unique.
      ForEachCell(a, b, [&](int x, int y, int z) {
        pairs.push_back({openvdb::Coord(bl[0] + x * kLeafDim, bl[1] + y * kLeafDim, bl[2] + z * kLeafDim), id});
        return true;
      });
      for (int c = 0; c < 8; ++c) {
        const openvdb::Coord leaf(bl[0] + fusion_detail::FloorDiv8(corner[0] + (c & 1)) * kLeafDim,
                                  bl[1] + fusion_detail::FloorDiv8(corner[1] + ((c >> 1) & 1)) * kLeafDim,
                                  bl[2] + fusion_detail::FloorDiv8(corner[2] + ((c >> 2) & 1)) * kLeafDim);
        bool known = false;
        for (size_t j = pairs.size(); j-- > first && !known;) known = pairs[j].leaf == leaf;
        if (!known) pairs.push_back({leaf, id});
      }
    }
  }

  IntegrationStats stats;
  std::vector<Ray> rays;
  for (const auto& r : rays_of) rays.insert(rays.end(), r.begin(), r.end());
  stats.points = rays.size();
  if (rays.empty()) return stats;

  // Pass 2 (serial): dense leaf ids in first-touch order, then each leaf's rays in ray order (counting sort),
  // so the result does not depend on the thread count.
  fusion_detail::LeafIndex index(rays.size() / 4 + 64);
  size_t total_pairs = 0;
  for (const auto& p : pairs_of) total_pairs += p.size();
  std::vector<std::uint32_t> leaf_id(total_pairs), ray_global(total_pairs);
  {
    size_t q = 0;
    std::uint32_t ray_offset = 0;
    openvdb::Coord last = openvdb::Coord::max();
    std::uint32_t last_id = 0;
    for (size_t t = 0; t < pairs_of.size(); ++t) {
      for (const Pair& pair : pairs_of[t]) {
        if (pair.leaf != last) last = pair.leaf, last_id = index.Insert(pair.leaf);
        leaf_id[q] = last_id;
        ray_global[q++] = ray_offset + pair.ray;
      }
      ray_offset += static_cast<std::uint32_t>(rays_of[t].size());
      std::vector<Pair>().swap(pairs_of[t]);
    }
  }
  const size_t n_leaves = index.origins().size();
  std::vector<std::uint32_t> leaf_start(n_leaves + 1, 0), ray_of(total_pairs);
  for (std::uint32_t id : leaf_id) ++leaf_start[id + 1];
  for (size_t l = 0; l < n_leaves; ++l) leaf_start[l + 1] += leaf_start[l];
  {
    std::vector<std::uint32_t> next(leaf_start.begin(), leaf_start.end() - 1);
    for (size_t q = 0; q < total_pairs; ++q) ray_of[next[leaf_id[q]]++] = ray_global[q];
  }

  // Pass 3 (parallel over leaves): each leaf applies its rays' updates in ray order.
  const bool color = config.integrate_color;
  if (color) volume.EnableColor();
  fusion_detail::LeafBatch batch(volume, index.TakeOrigins(), color);
  ScanKernel k;
  k.rays = &rays;
  k.leaf_start = &leaf_start;
  k.ray_of = &ray_of;
  k.colors = color ? &points_sensor.colors : nullptr;
  k.base = base;
  for (int i = 0; i < 3; ++i) k.origin[i] = static_cast<float>(o_rel[i]);
  k.voxel = static_cast<float>(vs);
  k.trunc = static_cast<float>(volume.truncation_m());
  k.max_weight = config.max_weight;
  k.weighting = config.weighting;
  k.space_carving = config.space_carving;
  k.codec = volume.codec();
  fusion_detail::UpdateLeaves(batch, k, threads, stats);
  return stats;
}

}  // namespace voxfuse
