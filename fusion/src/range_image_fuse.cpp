#include "range_image_fuse.hpp"

#include <voxfuse/core/error.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>

#include "common.hpp"
#include "leaf_index.hpp"

namespace voxfuse::fusion_detail {
namespace {

/// How far off a bin's edge a voxel centre may take the bin when its own bin is empty: half a voxel diagonal.
inline double LateralReach(double vs) { return 0.5 * std::sqrt(3.0) * vs; }

inline int FloorDiv8(long long v) { return static_cast<int>(v >= 0 ? v / 8 : -((-v + 7) / 8)); }

/// A marked leaf and the range interval [lo, hi] (from the sensor) of the bands that reach it: no voxel outside
/// it can be in any of those bins' bands, so the kernel skips it before projecting.
struct MarkedLeaf {
  openvdb::Coord origin;
  float lo_m, hi_m;
};

/// Per-thread list of marked leaves with a small cache that merges repeats of the last few leaves.
class LeafMarker {
 public:
  explicit LeafMarker(std::vector<MarkedLeaf>& out) : out_(out) { recent_.fill({openvdb::Coord::max(), 0}); }
  /// Every leaf whose voxel-centre box meets the world box [lo, hi], with the band's range interval.
  void Box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double inv_vs, float band_lo_m, float band_hi_m) {
    std::array<int, 3> l0, l1;
    for (int k = 0; k < 3; ++k) {
      l0[k] = FloorDiv8(static_cast<long long>(std::ceil(lo[k] * inv_vs - 1e-3)));
      l1[k] = FloorDiv8(static_cast<long long>(std::floor(hi[k] * inv_vs + 1e-3)));
    }
    for (int i = l0[0]; i <= l1[0]; ++i)
      for (int j = l0[1]; j <= l1[1]; ++j)
        for (int k = l0[2]; k <= l1[2]; ++k)
          Push(openvdb::Coord(i * kLeafDim, j * kLeafDim, k * kLeafDim), band_lo_m, band_hi_m);
  }

 private:
  void Push(const openvdb::Coord& c, float lo, float hi) {
    for (const auto& r : recent_)
      if (r.first == c) {
        MarkedLeaf& m = out_[r.second];
        m.lo_m = std::min(m.lo_m, lo);
        m.hi_m = std::max(m.hi_m, hi);
        return;
      }
    recent_[next_++ % recent_.size()] = {c, out_.size()};
    out_.push_back({c, lo, hi});
  }
  std::vector<MarkedLeaf>& out_;
  std::array<std::pair<openvdb::Coord, size_t>, 16> recent_;
  size_t next_ = 0;
};

struct MarkedLeaves {
  std::vector<openvdb::Coord> origins;
  std::vector<float> lo_m, hi_m;  ///< per origin
};

/// The leaves a bin's band (or carved segment) reaches, as boxes around chunks of the segment.
MarkedLeaves MarkLeaves(const SphericalImage& img, const Pose& T_world_sensor, double vs, double trunc,
                        const SphericalFuseParams& p) {
  const int threads = p.num_threads;
  std::vector<std::vector<MarkedLeaf>> per_thread(static_cast<size_t>(threads));
  const Eigen::Matrix3d R = T_world_sensor.linear();
  const Eigen::Vector3d o = T_world_sensor.translation();
  const double inv_vs = 1.0 / vs, chunk = 0.5 * kLeafDim * vs;  // short chunks keep the boxes tight
  const double lateral = LateralReach(vs) * 1.01;  // voxels may take an adjacent bin within this distance
  // Bin centre directions by angle addition: per-row elevation and phase, per-column azimuth offset.
  std::vector<double> col_cos(static_cast<size_t>(img.cols)), col_sin(static_cast<size_t>(img.cols));
  for (int c = 0; c < img.cols; ++c) {
    col_cos[static_cast<size_t>(c)] = std::cos(c * static_cast<double>(img.az_step));
    col_sin[static_cast<size_t>(c)] = std::sin(c * static_cast<double>(img.az_step));
  }
#pragma omp parallel num_threads(threads)
  {
    LeafMarker marker(per_thread[static_cast<size_t>(omp_get_thread_num())]);
#pragma omp for schedule(static)
    for (int row = 0; row < img.rows; ++row) {
      double half = 0.0;
      const Eigen::Vector3d d0 = img.BinCentre(row, 0, &half);  // column 0: cos(el) (cos az0, sin az0), sin(el)
      const double cos_h = std::cos(std::min(half, 1.5)), sin_h = std::sin(std::min(half, 1.5));
      for (int col = 0; col < img.cols; ++col) {
        const float range = img.range[static_cast<size_t>(row) * img.cols + col];
        if (!(range > 0.0f)) continue;
        const double cc = col_cos[static_cast<size_t>(col)], cs = col_sin[static_cast<size_t>(col)];
        const Eigen::Vector3d d = R * Eigen::Vector3d(d0.x() * cc - d0.y() * cs, d0.y() * cc + d0.x() * cs, d0.z());
        const double t1 = range + trunc;
        const double t0 = p.space_carving ? std::min<double>(p.min_range_m, range - trunc) : range - trunc;
        const auto band_lo = static_cast<float>(std::max(0.0, t0)), band_hi = static_cast<float>(t1);
        for (double a = std::max(0.0, t0); a < t1; a += chunk) {
          const double b = std::min(t1, a + chunk);
          // Directions within `half` of d at ranges [a, b]: along d in [a cos, b], at most b sin off it.
          const Eigen::Vector3d pa = o + d * (a * cos_h), pb = o + d * b;
          const Eigen::Vector3d pad = Eigen::Vector3d::Constant(b * sin_h + lateral + 1e-4 * vs);
          marker.Box(pa.cwiseMin(pb) - pad, pa.cwiseMax(pb) + pad, inv_vs, band_lo, band_hi);
        }
      }
    }
  }
  size_t total = 0;
  for (const auto& v : per_thread) total += v.size();
  LeafIndex index(total / 4 + 64);
  MarkedLeaves marked;
  for (const auto& v : per_thread)  // thread order, and min / max do not depend on it anyway
    for (const MarkedLeaf& m : v) {
      const std::uint32_t id = index.Insert(m.origin);
      if (id == marked.lo_m.size()) {
        marked.lo_m.push_back(m.lo_m);
        marked.hi_m.push_back(m.hi_m);
      } else {
        marked.lo_m[id] = std::min(marked.lo_m[id], m.lo_m);
        marked.hi_m[id] = std::max(marked.hi_m[id], m.hi_m);
      }
    }
  marked.origins = index.TakeOrigins();
  return marked;
}

/// Everything the per-leaf kernel needs, in float.
struct Kernel {
  const SphericalImage* img = nullptr;
  const float* leaf_lo_m = nullptr;  ///< per leaf: range interval of the bands that marked it
  const float* leaf_hi_m = nullptr;
  float range_slack_m = 0;           ///< float rounding allowance on that interval
  Eigen::Matrix3d R_sw;
  Eigen::Vector3d t_sw;
  Eigen::Matrix3f R_sw_vs;
  double vs = 0;
  float trunc = 0, min_range = 0, max_weight = 0, reach2 = 0, lateral = 0;
  Weighting weighting = Weighting::kConstant;
  bool carving = false;

  size_t Run(LeafBatch& batch, size_t i) const {
    const openvdb::Coord& o = batch.origin(i);
    const Eigen::Vector3f base = (R_sw * (Eigen::Vector3d(o.x(), o.y(), o.z()) * vs) + t_sw).cast<float>();
    const Eigen::Vector3f ax = R_sw_vs.col(0), ay = R_sw_vs.col(1), az = R_sw_vs.col(2);
    const float* range = img->range.data();
    const bool color = !img->rgb.empty();
    // Voxels outside the marking bands' range interval are in no band: skipped before any angle is computed.
    const float lo = std::max(0.0f, leaf_lo_m[i] - range_slack_m), hi = leaf_hi_m[i] + range_slack_m;
    const float lo2 = lo * lo, hi2 = std::min(reach2, hi * hi);
    LeafView view;
    bool have_leaf = false;
    size_t updates = 0;
    for (int x = 0; x < kLeafDim; ++x) {
      for (int y = 0; y < kLeafDim; ++y) {
        Eigen::Vector3f p = base + static_cast<float>(x) * ax + static_cast<float>(y) * ay;
        const openvdb::Index row = static_cast<openvdb::Index>((x << 6) | (y << 3));
        for (int z = 0; z < kLeafDim; ++z, p += az) {
          const float r2 = p.squaredNorm();
          if (!(r2 <= hi2 && r2 >= lo2 && r2 > 0.0f)) continue;
          const float r = std::sqrt(r2);
          const float reach = lateral / r;
          const SphericalImage::Projection pr = img->Project(p.x(), p.y(), p.z(), r, reach);
          if (pr.row < 0) continue;
          // The voxel's own bin when its return puts the voxel in the band; else the nearest adjacent bin
          // (edge within half a voxel diagonal) that does: the rays crossing the voxel's cell. Otherwise free
          // space by its own bin (carved) or occluded / unobserved (left alone).
          long long bin = static_cast<long long>(pr.row) * img->cols + pr.col;
          float measured = range[bin];
          float sdf = measured - r;
          if (!(measured > 0.0f && std::abs(sdf) <= trunc)) {
            const long long nb = img->NearestInBand(pr, reach, r, trunc);
            if (nb >= 0) {
              bin = nb, measured = range[bin], sdf = measured - r;
            } else {
              if (!(measured > 0.0f) || pr.outside > 0.0f || sdf < -trunc) continue;
              if (!carving || r < min_range) continue;
              sdf = trunc;
            }
          }
          const float w = SampleWeight(weighting, sdf, trunc);
          if (w <= 0.0f) continue;
          if (!have_leaf) view = MakeView(batch.Acquire(i)), have_leaf = true;
          UpdateVoxel(view, row | static_cast<openvdb::Index>(z), sdf, w, max_weight,
                      color ? img->rgb[static_cast<size_t>(bin)].data() : nullptr);
          ++updates;
        }
      }
    }
    if (have_leaf) SyncMasks(view);
    return updates;
  }
};

}  // namespace

void RequireReachInRange(const std::string& fn, const Volume& volume, const Pose& T_world_sensor, double reach_m) {
  const Eigen::Vector3d o = T_world_sensor.translation();
  const double inv_vs = 1.0 / volume.voxel_size_m();
  Require(InRange(o - Eigen::Vector3d::Constant(reach_m), inv_vs) &&
              InRange(o + Eigen::Vector3d::Constant(reach_m), inv_vs),
          fn + ": a return lies beyond the volume's index range (" + std::to_string(reach_m) +
              " m from the sensor)");
}

IntegrationStats FuseSpherical(Volume& volume, SphericalImage& image, const Pose& T_world_sensor,
                               const SphericalFuseParams& params) {
  IntegrationStats stats;
  const double vs = volume.voxel_size_m(), trunc = volume.truncation_m();
  MarkedLeaves marked = MarkLeaves(image, T_world_sensor, vs, trunc, params);
  if (marked.origins.empty()) return stats;
  image.ComputeNeighbourBounds(params.num_threads);
  const bool with_color = !image.rgb.empty();
  if (with_color) volume.EnableColor();
  LeafBatch batch(volume, std::move(marked.origins), with_color);
  Kernel k;
  k.img = &image;
  k.leaf_lo_m = marked.lo_m.data();
  k.leaf_hi_m = marked.hi_m.data();
  k.range_slack_m = static_cast<float>(0.01 * vs);
  k.R_sw = T_world_sensor.linear().transpose();
  k.t_sw = -(k.R_sw * T_world_sensor.translation());
  k.vs = vs;
  k.R_sw_vs = (k.R_sw * vs).cast<float>();
  k.trunc = static_cast<float>(trunc);
  k.min_range = static_cast<float>(params.min_range_m);
  k.max_weight = params.max_weight;
  k.weighting = params.weighting;
  k.carving = params.space_carving;
  const float reach = image.max_range + static_cast<float>(trunc) * 1.001f;
  k.reach2 = reach * reach;
  k.lateral = static_cast<float>(LateralReach(vs));
  UpdateLeaves(batch, k, params.num_threads, stats);
  return stats;
}

}  // namespace voxfuse::fusion_detail
