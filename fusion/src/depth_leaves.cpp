#include "depth_leaves.hpp"

#include <voxfuse/core/error.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <vector>

#include "common.hpp"
#include "lanes.hpp"

namespace voxfuse::fusion_detail {
namespace {

constexpr int kTile = 8;  // pixels per tile edge before splitting

/// Valid-depth range of one kTile x kTile tile (lo > hi: no valid pixel).
struct TileRange {
  float lo = INFINITY, hi = -INFINITY;
  std::uint32_t valid = 0;
};

/// The range of one tile, L::kCount pixels at a time (lanes.hpp). Always inlined: takes its caller's
/// instruction set. Validity is the voxel kernel's: min_depth <= d <= max_depth in float.
template <class L>
inline __attribute__((always_inline)) TileRange OneTileRange(const DepthImage& depth, int u0, int u1, int v0, int v1,
                                                             float dmin, float dmax) {
  using V = typename L::Float;
  using VI = typename L::Int;
  constexpr int kN = L::kCount;
  const V lo_ok = V{} + dmin, hi_ok = V{} + dmax, inf = V{} + INFINITY, ninf = -inf;
  V lo = inf, hi = ninf;
  VI valid_v = VI{};
  TileRange t;
  for (int v = v0; v < v1; ++v) {
    const float* row = &depth.data[static_cast<size_t>(v) * depth.width];
    int u = u0;
    for (; u + kN <= u1; u += kN) {
      const V d = Load<V>(row + u);
      const VI ok = (d >= lo_ok) & (d <= hi_ok);  // also rejects NaN
      lo = Min(lo, Select(ok, d, inf)), hi = Max(hi, Select(ok, d, ninf));
      valid_v -= ok;  // true lanes are -1
    }
    for (; u < u1; ++u) {
      const float d = row[u];
      if (!(d >= dmin && d <= dmax)) continue;
      t.lo = std::min(t.lo, d), t.hi = std::max(t.hi, d), ++t.valid;
    }
  }
  for (int l = 0; l < kN; ++l) {
    t.lo = std::min(t.lo, lo[l]), t.hi = std::max(t.hi, hi[l]);
    t.valid += static_cast<std::uint32_t>(valid_v[l]);
  }
  return t;
}

template <class L>
inline __attribute__((always_inline)) void TileRangeRow(const DepthImage& depth, int tr, float dmin, float dmax,
                                                        TileRange* out) {
  const int v0 = tr * kTile, v1 = std::min(v0 + kTile, depth.height), cols = (depth.width + kTile - 1) / kTile;
  for (int tc = 0; tc < cols; ++tc)
    out[tc] = OneTileRange<L>(depth, tc * kTile, std::min((tc + 1) * kTile, depth.width), v0, v1, dmin, dmax);
}

#if defined(VOXFUSE_AVX2_KERNELS)
__attribute__((target("avx2"))) void TileRangeRowAvx2(const DepthImage& depth, int tr, float dmin, float dmax,
                                                      TileRange* out) {
  TileRangeRow<Lanes8>(depth, tr, dmin, dmax, out);
}
#endif

/// The ranges of every tile (row-major), one row of tiles per iteration; 8 pixels at a time with AVX2.
std::vector<TileRange> TileRanges(const DepthImage& depth, float dmin, float dmax, int num_threads) {
  const int cols = (depth.width + kTile - 1) / kTile, rows = (depth.height + kTile - 1) / kTile;
  std::vector<TileRange> tiles(static_cast<size_t>(cols) * rows);
  const bool avx2 = UseAvx2();
#pragma omp parallel for num_threads(num_threads) schedule(static)
  for (int tr = 0; tr < rows; ++tr) {
    TileRange* out = &tiles[static_cast<size_t>(tr) * cols];
#if defined(VOXFUSE_AVX2_KERNELS)
    if (avx2) {
      TileRangeRowAvx2(depth, tr, dmin, dmax, out);
      continue;
    }
#endif
    (void)avx2;
    TileRangeRow<Lanes4>(depth, tr, dmin, dmax, out);
  }
  return tiles;
}

/// Leaf indices (origin / 8) per axis whose voxel centres' span [8 i v, (8 i + 7) v] meets the band's box:
/// lo[ax] .. hi[ax] (lo > hi: none). An open side is clamped to the index range (kMaxIndex / 8).
struct LeafRange {
  int lo[3], hi[3];
};

LeafRange BoxLeafRange(const DepthBand& band) {
  const double v = band.voxel_size_m, limit = kMaxIndex / kLeafDim + 2.0;
  // The first leaf whose last centre reaches box_min, the last whose first centre is within box_max; the
  // estimate is corrected by the exact tests, so rounding in the division cannot move a leaf in or out.
  const auto last_at_least = [&](int i, double mn) {
    return (kLeafDim * static_cast<double>(i) + kLeafDim - 1) * v >= mn;
  };
  const auto first_at_most = [&](int i, double mx) { return kLeafDim * static_cast<double>(i) * v <= mx; };
  LeafRange r;
  for (int ax = 0; ax < 3; ++ax) {
    const double mn = band.box_min_m[ax], mx = band.box_max_m[ax];
    int lo = static_cast<int>(-limit), hi = static_cast<int>(limit);
    if (mn > -limit * kLeafDim * v) {
      lo = static_cast<int>(std::ceil(std::min((mn / v - (kLeafDim - 1)) / kLeafDim, limit)));
      while (lo > -limit && last_at_least(lo - 1, mn)) --lo;
      while (lo < limit && !last_at_least(lo, mn)) ++lo;
    }
    if (mx < limit * kLeafDim * v) {
      hi = static_cast<int>(std::floor(std::max(mx / v / kLeafDim, -limit)));
      while (hi < limit && first_at_most(hi + 1, mx)) ++hi;
      while (hi > -limit && !first_at_most(hi, mx)) --hi;
    }
    r.lo[ax] = lo, r.hi[ax] = hi;
  }
  return r;
}

/// Plane n . q + k >= 0 in leaf units (q = world point / leaf edge).
struct Plane {
  double n[3];
  double k;
};

class TileCollector {
 public:
  TileCollector(const DepthImage& depth, const PinholeCamera& camera, const Pose& T_world_camera, const DepthBand& band,
                const LeafRange& box, float dmin, float dmax, std::vector<openvdb::Coord>& out)
      : depth_(depth), cam_(camera), band_(band), box_(box), dmin_(dmin), dmax_(dmax), out_(out) {
    leaf_m_ = band.voxel_size_m * kLeafDim;
    inv_leaf_ = 1.0 / leaf_m_;
    const Eigen::Matrix3d R_wc = T_world_camera.linear();
    c_ = T_world_camera.translation() * inv_leaf_;
    for (int ax = 0; ax < 3; ++ax) {
      C0_[ax] = R_wc(ax, 0), C1_[ax] = R_wc(ax, 1), C2_[ax] = R_wc(ax, 2);
      nC0_[ax] = -C0_[ax], nC1_[ax] = -C1_[ax], nC2_[ax] = -C2_[ax];
      X_[ax] = C0_[ax] * inv_leaf_, Y_[ax] = C1_[ax] * inv_leaf_, Z_[ax] = C2_[ax] * inv_leaf_;
    }
    for (int k = 0; k < 3; ++k) cc_[k] = R_wc.col(k).dot(c_);
    // Box of a leaf's voxel centres in leaf units: [i, i + 7/8] per axis, padded by 1e-3 voxel.
    pad_ = 1e-3 / kLeafDim;
    span_ = (kLeafDim - 1.0) / kLeafDim + 2.0 * pad_;
  }

  /// Emits the leaves of the tile with top-left pixel (u0, v0) and edge `size` (clipped to the image), whose
  /// valid depths lie in [lo, hi]; splits it into quadrants while its depth spread exceeds a leaf.
  void Tile(int u0, int v0, int size, float lo, float hi) {
    const int u1 = std::min(u0 + size, depth_.width), v1 = std::min(v0 + size, depth_.height);
    if (size > 1 && hi - lo > leaf_m_) {
      const int h = size / 2;
      for (int q = 0; q < 4; ++q) {
        const int qu = u0 + (q & 1) * h, qv = v0 + (q >> 1) * h;
        float qlo = INFINITY, qhi = -INFINITY;
        for (int v = qv; v < std::min(qv + h, v1); ++v) {
          const float* row = &depth_.data[static_cast<size_t>(v) * depth_.width];
          for (int u = qu; u < std::min(qu + h, u1); ++u) {
            const float d = row[u];
            if (!(d >= dmin_ && d <= dmax_)) continue;
            qlo = std::min(qlo, d), qhi = std::max(qhi, d);
          }
        }
        if (qlo <= qhi) Tile(qu, qv, h, qlo, qhi);
      }
      return;
    }
    const double trunc = band_.truncation_m;
    double z_near = lo - trunc;
    if (band_.space_carving) z_near = std::min(z_near, band_.min_depth_m);
    z_near = std::max(z_near, 1e-4);
    const double z_far = hi + trunc;
    // Long slabs (space carving) are cut into chunks so each chunk's bounding box stays tight.
    const double chunk = 2.0 * leaf_m_;
    for (double z = z_near; z < z_far; z += chunk) Slab(u0, v0, u1, v1, z, std::min(z + chunk, z_far));
  }

 private:
  /// Half-space n . q + k >= 0 with n = n0 + t n1 (world) and k = -(n . camera centre) + offset; the box term
  /// makes n . idx + k the largest value over a leaf box [idx - pad, idx - pad + span].
  Plane MakePlane(const double* n0, const double* n1, double t, double k0, double offset) const {
    Plane p;
    p.k = k0 + offset;
    for (int ax = 0; ax < 3; ++ax) {
      p.n[ax] = n0[ax] + t * n1[ax];
      p.k += std::max(0.0, p.n[ax] * span_) - p.n[ax] * pad_;
    }
    return p;
  }

  void Slab(int u0, int v0, int u1, int v1, double z0, double z1) {
    // Pixel u covers [u - 0.5, u + 0.5): voxels rounding into the tile have x/z in [a, b], y/z in [c, e].
    // Padded by 0.01 px and 0.1 mm so float rounding in the voxel kernel cannot fall outside the slab.
    const double a = (u0 - 0.51 - cam_.cx) / cam_.fx, b = (u1 - 0.49 - cam_.cx) / cam_.fx;
    const double c = (v0 - 0.51 - cam_.cy) / cam_.fy, e = (v1 - 0.49 - cam_.cy) / cam_.fy;
    z0 -= 1e-4, z1 += 1e-4;
    // Box of the slab's 8 corners c + z R (x, y, 1) / leaf: per axis the ray component is X x + Y y + Z, so its
    // extremes over the 4 corner rays are sums of per-term extremes; z > 0 scales them monotonically.
    double lo[3], hi[3];
    for (int ax = 0; ax < 3; ++ax) {
      const double ra = X_[ax] * a, rb = X_[ax] * b, rc = Y_[ax] * c + Z_[ax], re = Y_[ax] * e + Z_[ax];
      const double r_lo = std::min(ra, rb) + std::min(rc, re), r_hi = std::max(ra, rb) + std::max(rc, re);
      lo[ax] = c_[ax] + std::min(r_lo * z0, r_lo * z1);
      hi[ax] = c_[ax] + std::max(r_hi * z0, r_hi * z1);
    }
    // Side planes through the camera centre (camera normals (1, 0, -a), (-1, 0, b), (0, 1, -c), (0, -1, e)),
    // then z >= z0 and z <= z1.
    const double zero[3] = {0.0, 0.0, 0.0};
    const std::array<Plane, 6> planes = {MakePlane(C0_, C2_, -a, -cc_[0], a * cc_[2]),
                                         MakePlane(nC0_, C2_, b, cc_[0], -b * cc_[2]),
                                         MakePlane(C1_, C2_, -c, -cc_[1], c * cc_[2]),
                                         MakePlane(nC1_, C2_, e, cc_[1], -e * cc_[2]),
                                         MakePlane(C2_, zero, 0.0, -cc_[2], -z0 * inv_leaf_),
                                         MakePlane(nC2_, zero, 0.0, cc_[2], z1 * inv_leaf_)};
    // Candidates: the leaves holding the voxels floor(lo) .. ceil(hi) of the box. The plane tests keep some
    // boxes just outside the slab (they bound each plane separately), which this range lets through: the set
    // of leaves whose free space a frame updates depends on it.
    // Index arithmetic without libm calls (floor is one on baseline x86-64); |q| < 2^27 (kMaxIndex / 8).
    const auto floor_i = [](double q) {
      const int t = static_cast<int>(q);
      return t - (q < t ? 1 : 0);
    };
    const auto leaf_lo = [&](double q) { return FloorDiv8(floor_i(q * kLeafDim)); };
    const auto leaf_hi = [&](double q) { return FloorDiv8(-floor_i(-q * kLeafDim)); };
    // The box (per slab, never per voxel): i, j and the end of k are clipped, since s restarts for every (i, j);
    // below the box's k the sums s still advance from k0 as without a box, so their rounding, and hence the
    // leaf set, stays the same.
    const int i0 = std::max(leaf_lo(lo[0]), box_.lo[0]), i1 = std::min(leaf_hi(hi[0]), box_.hi[0]);
    const int j0 = std::max(leaf_lo(lo[1]), box_.lo[1]), j1 = std::min(leaf_hi(hi[1]), box_.hi[1]);
    const int k0 = leaf_lo(lo[2]), k1 = std::min(leaf_hi(hi[2]), box_.hi[2]), k_in = std::max(k0, box_.lo[2]);
    for (int i = i0; i <= i1; ++i)
      for (int j = j0; j <= j1; ++j) {
        double s[6];
        for (int p = 0; p < 6; ++p) s[p] = planes[p].k + planes[p].n[0] * i + planes[p].n[1] * j + planes[p].n[2] * k0;
        for (int k = k0; k < k_in && k <= k1; ++k)
          for (int p = 0; p < 6; ++p) s[p] += planes[p].n[2];
        for (int k = k_in; k <= k1; ++k) {
          bool inside = true;
          for (int p = 0; p < 6; ++p) {
            inside &= s[p] >= 0.0;
            s[p] += planes[p].n[2];
          }
          if (inside) Push(openvdb::Coord(i * kLeafDim, j * kLeafDim, k * kLeafDim));
        }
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
  const DepthBand& band_;
  const LeafRange& box_;
  float dmin_, dmax_;
  std::vector<openvdb::Coord>& out_;
  Eigen::Vector3d c_;                      // camera centre in leaf units
  double C0_[3], C1_[3], C2_[3];           // camera axes in the world frame
  double nC0_[3], nC1_[3], nC2_[3];        // and their negatives
  double X_[3], Y_[3], Z_[3];              // the axes per leaf edge
  double cc_[3];                           // camera axes . camera centre
  double leaf_m_ = 0.0, inv_leaf_ = 0.0, pad_ = 0.0, span_ = 0.0;
  std::array<openvdb::Coord, 8> recent_{openvdb::Coord::max(), openvdb::Coord::max(), openvdb::Coord::max(),
                                        openvdb::Coord::max(), openvdb::Coord::max(), openvdb::Coord::max(),
                                        openvdb::Coord::max(), openvdb::Coord::max()};
  size_t next_ = 0;
};

/// Sorted unique origins of `lists`: a bitmap over their bounding box when it is small (the scan yields the
/// (x, y, z)-lexicographic order of openvdb::Coord), else sort + unique.
std::vector<openvdb::Coord> SortedUnique(const std::vector<std::vector<openvdb::Coord>>& lists) {
  size_t total = 0;
  openvdb::Coord lo = openvdb::Coord::max(), hi = openvdb::Coord::min();
  for (const auto& l : lists) {
    total += l.size();
    for (const auto& c : l) lo.minComponent(c), hi.maxComponent(c);
  }
  std::vector<openvdb::Coord> out;
  if (total == 0) return out;
  const auto span = [](int a, int b) { return (static_cast<long long>(b) - a) / kLeafDim + 1; };
  const long long nx = span(lo.x(), hi.x()), ny = span(lo.y(), hi.y()), nz = span(lo.z(), hi.z());
  // In double: three spans of up to 2^28 leaves would overflow 64 bits.
  const double cells_d = static_cast<double>(nx) * static_cast<double>(ny) * static_cast<double>(nz);
  if (cells_d > static_cast<double>(1 << 24) || cells_d > 64.0 * static_cast<double>(total)) {
    out.reserve(total);
    for (const auto& l : lists) out.insert(out.end(), l.begin(), l.end());
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }
  const long long cells = nx * ny * nz;
  std::vector<std::uint64_t> bits(static_cast<size_t>((cells + 63) / 64), 0);
  for (const auto& l : lists)
    for (const auto& c : l) {
      const long long idx = (static_cast<long long>((c.x() - lo.x()) / kLeafDim) * ny + (c.y() - lo.y()) / kLeafDim) * nz +
                            (c.z() - lo.z()) / kLeafDim;
      bits[static_cast<size_t>(idx >> 6)] |= std::uint64_t(1) << (idx & 63);
    }
  out.reserve(total);
  for (size_t w = 0; w < bits.size(); ++w)
    for (std::uint64_t word = bits[w]; word; word &= word - 1) {
      const long long idx = static_cast<long long>(w) * 64 + __builtin_ctzll(word);
      const long long z = idx % nz, y = (idx / nz) % ny, x = idx / (nz * ny);
      out.emplace_back(lo.x() + static_cast<int>(x) * kLeafDim, lo.y() + static_cast<int>(y) * kLeafDim,
                       lo.z() + static_cast<int>(z) * kLeafDim);
    }
  return out;
}

}  // namespace

DepthLeaves CollectDepthLeaves(const DepthImage& depth, const PinholeCamera& camera, const Pose& T_world_camera,
                               const DepthBand& band, int num_threads) {
  DepthLeaves result;
  // Pass 1: each tile's valid depth range; valid pixels and the farthest valid depth, to check the frustum
  // against the index range. Validity in float, as the voxel kernel tests it.
  const float dmin = static_cast<float>(band.min_depth_m), dmax = static_cast<float>(band.max_depth_m);
  const std::vector<TileRange> tiles = TileRanges(depth, dmin, dmax, num_threads);
  size_t valid = 0;
  float far = 0.0f;
  for (const TileRange& t : tiles)
    if (t.valid) valid += t.valid, far = std::max(far, t.hi);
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

  const LeafRange box = BoxLeafRange(band);
  for (int ax = 0; ax < 3; ++ax)
    if (box.lo[ax] > box.hi[ax]) return result;  // no leaf meets the box

  // Pass 2: tiles, one row of tiles per iteration, into per-thread lists.
  const int tile_rows = (depth.height + kTile - 1) / kTile, tile_cols = (depth.width + kTile - 1) / kTile;
  std::vector<std::vector<openvdb::Coord>> per_thread(static_cast<size_t>(num_threads));
#pragma omp parallel num_threads(num_threads)
  {
    auto& out = per_thread[static_cast<size_t>(omp_get_thread_num())];
    TileCollector collector(depth, camera, T_world_camera, band, box, dmin, dmax, out);
#pragma omp for schedule(dynamic, 1)
    for (int tr = 0; tr < tile_rows; ++tr)
      for (int tc = 0; tc < tile_cols; ++tc) {
        const TileRange& t = tiles[static_cast<size_t>(tr) * tile_cols + tc];
        if (t.valid) collector.Tile(tc * kTile, tr * kTile, kTile, t.lo, t.hi);
      }
  }
  result.origins = SortedUnique(per_thread);
  return result;
}

}  // namespace voxfuse::fusion_detail
