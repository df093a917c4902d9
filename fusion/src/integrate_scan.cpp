#include <voxfuse/fusion/integrate_scan.hpp>

#include <voxfuse/core/error.hpp>

#include <atomic>
#include <cmath>
#include <string>

#include "common.hpp"
#include "leaf_index.hpp"
#include "ray_walk.hpp"

namespace voxfuse {
namespace {

using fusion_detail::kLeafDim;

struct Ray {
  Eigen::Vector3f dir;  ///< unit, world frame
  float range = 0;      ///< sensor to point [m]
  float t0 = 0, t1 = 0; ///< the segment to update [m along the ray]
};

struct LeafHit {
  openvdb::Coord origin;
  std::uint32_t ray = 0;
};

void Validate(const Volume& volume, const Pose& T_world_sensor, const ScanIntegrationConfig& config) {
  fusion_detail::ValidateCommon("IntegrateScan", volume, T_world_sensor, config.min_range_m, config.max_range_m,
                                config.max_weight, config.num_threads, "range");
}

}  // namespace

IntegrationStats IntegrateScan(Volume& volume, const PointCloud& points_sensor, const Pose& T_world_sensor,
                               const ScanIntegrationConfig& config) {
  Validate(volume, T_world_sensor, config);
  Require(points_sensor.size() < (1ull << 31), "IntegrateScan: too many points in one scan");
  const int threads = fusion_detail::ThreadCount(config.num_threads);
  const double vs = volume.voxel_size_m(), inv_vs = 1.0 / vs, trunc = volume.truncation_m();
  const Eigen::Vector3d origin_w = T_world_sensor.translation();
  const Eigen::Vector3d q_origin = origin_w * inv_vs + Eigen::Vector3d::Constant(0.5);  // cell-aligned index
  const long long n = static_cast<long long>(points_sensor.size());

  // Phase 1 (read-only): rays and the leaves each band segment crosses, per thread over contiguous chunks
  // so that concatenating the thread lists gives point order whatever the thread count.
  std::vector<Ray> rays(points_sensor.size());
  std::vector<std::vector<LeafHit>> hits(static_cast<size_t>(threads));
  std::atomic<bool> out_of_range{false};
  size_t valid = 0;
#pragma omp parallel num_threads(threads) reduction(+ : valid)
  {
    auto& out = hits[static_cast<size_t>(omp_get_thread_num())];
#pragma omp for schedule(static)
    for (long long i = 0; i < n; ++i) {
      Ray& ray = rays[static_cast<size_t>(i)];
      ray.range = -1.0f;
      const Eigen::Vector3d& p_s = points_sensor.points[static_cast<size_t>(i)];
      if (!p_s.allFinite()) continue;
      const double r = p_s.norm();
      if (!(r >= config.min_range_m && r <= config.max_range_m)) continue;
      const Eigen::Vector3d dir = T_world_sensor.linear() * (p_s / r);
      const double t1 = r + trunc;
      if (!fusion_detail::InRange(origin_w + dir * (t1 + vs), inv_vs)) {
        out_of_range = true;
        continue;
      }
      const double t0 = config.space_carving ? std::min(config.min_range_m, r - trunc) : std::max(0.0, r - trunc);
      ray.dir = dir.cast<float>(), ray.range = static_cast<float>(r);
      ray.t0 = static_cast<float>(t0), ray.t1 = static_cast<float>(t1);
      ++valid;
      const auto id = static_cast<std::uint32_t>(i);
      fusion_detail::WalkCells<double>(q_origin, dir * inv_vs, t0, t1, kLeafDim, [&](int x, int y, int z) {
        out.push_back({openvdb::Coord(x * kLeafDim, y * kLeafDim, z * kLeafDim), id});
        return true;
      });
    }
  }
  Require(!out_of_range, "IntegrateScan: a point lies beyond the volume's index range");
  IntegrationStats stats;
  stats.points = valid;

  // Phase 2 (serial): dense leaf ids in first-hit order, then rays bucketed per leaf in point order.
  size_t total = 0;
  for (const auto& h : hits) total += h.size();
  fusion_detail::LeafIndex index(total / 16 + 64);
  std::vector<std::uint32_t> hit_leaf(total);
  {
    size_t j = 0;
    openvdb::Coord last = openvdb::Coord::max();
    std::uint32_t last_id = 0;
    for (const auto& h : hits)
      for (const LeafHit& hit : h) {
        if (hit.origin != last) last = hit.origin, last_id = index.Insert(hit.origin);
        hit_leaf[j++] = last_id;
      }
  }
  const size_t leaves = index.origins().size();
  if (leaves == 0) return stats;
  std::vector<std::uint32_t> bucket_start(leaves + 1, 0), bucket_rays(total);
  for (std::uint32_t id : hit_leaf) ++bucket_start[id + 1];
  for (size_t l = 0; l < leaves; ++l) bucket_start[l + 1] += bucket_start[l];
  {
    std::vector<std::uint32_t> fill(bucket_start.begin(), bucket_start.end() - 1);
    size_t j = 0;
    for (const auto& h : hits)
      for (const LeafHit& hit : h) bucket_rays[fill[hit_leaf[j++]]++] = hit.ray;
  }
  hits.clear();

  // Phase 3 (parallel over leaves): walk each bucketed ray through the leaf's voxels.
  fusion_detail::LeafBatch batch(volume, index.TakeOrigins(), false);
  const float trunc_f = static_cast<float>(trunc), vs_f = static_cast<float>(vs);
  const float min_range_f = static_cast<float>(config.min_range_m);
  size_t updates = 0, touched = 0;
  const long long num_leaves = static_cast<long long>(leaves);
#pragma omp parallel for num_threads(threads) schedule(dynamic, 16) reduction(+ : updates, touched)
  for (long long l = 0; l < num_leaves; ++l) {
    const openvdb::Coord& o = batch.origin(static_cast<size_t>(l));
    // Leaf-local cell coordinates: voxel j of the leaf covers [j, j + 1) on each axis.
    const Eigen::Vector3f q0 = (q_origin - Eigen::Vector3d(o.x(), o.y(), o.z())).cast<float>();
    const Eigen::Vector3f c0 = (Eigen::Vector3d(o.x(), o.y(), o.z()) * vs - origin_w).cast<float>();
    fusion_detail::LeafView view;
    bool have_leaf = false;
    size_t leaf_updates = 0;
    for (std::uint32_t b = bucket_start[l]; b < bucket_start[l + 1]; ++b) {
      const Ray& ray = rays[bucket_rays[b]];
      const Eigen::Vector3f dq = ray.dir / vs_f;
      float ta = ray.t0, tb = ray.t1;
      if (!fusion_detail::ClipToBox<float>(q0, dq, 0.0f, static_cast<float>(kLeafDim), ta, tb)) continue;
      auto visit = [&](int x, int y, int z) {
        if (x < 0 || y < 0 || z < 0 || x >= kLeafDim || y >= kLeafDim || z >= kLeafDim) return true;
        const float t_c = (c0 + Eigen::Vector3f(x, y, z) * vs_f).dot(ray.dir);
        float sdf = ray.range - t_c;
        if (sdf < -trunc_f) return true;
        if (sdf > trunc_f) {
          if (!config.space_carving || t_c < min_range_f) return true;
          sdf = trunc_f;
        }
        const float w = fusion_detail::SampleWeight(config.weighting, sdf, trunc_f);
        if (w <= 0.0f) return true;
        if (!have_leaf) view = fusion_detail::MakeView(batch.Acquire(static_cast<size_t>(l))), have_leaf = true;
        fusion_detail::UpdateVoxel(view, static_cast<openvdb::Index>((x << 6) | (y << 3) | z), sdf, w,
                                   config.max_weight, nullptr);
        ++leaf_updates;
        return true;
      };
      fusion_detail::WalkCells<float>(q0, dq, ta, tb, 1.0f, visit);
    }
    if (have_leaf) fusion_detail::SyncMasks(view);
    updates += leaf_updates;
    touched += leaf_updates > 0 ? 1 : 0;
  }
  batch.Commit();
  stats.voxel_updates = updates;
  stats.leaves_touched = touched;
  return stats;
}

}  // namespace voxfuse
