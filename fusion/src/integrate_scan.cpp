#include <voxfuse/fusion/integrate_scan.hpp>

#include <voxfuse/core/error.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "common.hpp"
#include "leaf_index.hpp"

namespace voxfuse {
namespace {

using fusion_detail::kLeafDim;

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
/// loop or overshoot). fn(x, y, z, along) gets each cell shifted by `shift` and the running value of
/// along = along0 + cell . dir (exact up to float rounding: each axis step adds +-dir[k]).
template <typename Fn>
inline __attribute__((always_inline)) void ForEachCell(const float a[3], const float b[3], const int shift[3],
                                                        const float dir[3], float along0, Fn&& fn) {
  int cell[3], end[3], step[3], left = 0;
  float t_max[3], t_delta[3], d_along[3];
  for (int k = 0; k < 3; ++k) {
    cell[k] = FloorInt(a[k]);
    end[k] = FloorInt(b[k]);
    const float d = b[k] - a[k];
    step[k] = end[k] > cell[k] ? 1 : (end[k] < cell[k] ? -1 : 0);
    left += std::abs(end[k] - cell[k]);
    d_along[k] = static_cast<float>(step[k]) * dir[k];
    if (step[k] == 0 || d == 0.0f) {
      t_max[k] = INFINITY, t_delta[k] = INFINITY;
    } else {
      t_delta[k] = 1.0f / std::abs(d);
      t_max[k] = (step[k] > 0 ? (cell[k] + 1.0f - a[k]) : (a[k] - cell[k])) * t_delta[k];
    }
    cell[k] += shift[k];
    end[k] += shift[k];
  }
  float along = along0 + cell[0] * dir[0] + cell[1] * dir[1] + cell[2] * dir[2];
  fn(cell[0], cell[1], cell[2], along);
  for (; left > 0; --left) {
    int k = 0;
    float best = INFINITY;
    for (int j = 0; j < 3; ++j)
      if (cell[j] != end[j] && t_max[j] <= best) best = t_max[j], k = j;
    cell[k] += step[k];
    t_max[k] += t_delta[k];
    along += d_along[k];
    fn(cell[0], cell[1], cell[2], along);
  }
}

/// A piece of one ray's updated interval, at most kChunk voxels long, so every voxel it updates (and the 8
/// around the return) lies within 5 voxels of its midpoint: inside the 3^3 leaves around the midpoint's leaf.
struct Segment {
  float dir[3];          ///< unit direction
  float range;           ///< sensor-to-return distance [voxels]
  float ta, tb;          ///< the piece [ta, tb] of the ray [voxels]
  float weight;          ///< returns merged into the ray (observation weight per sample)
  std::uint32_t ray;     ///< index of the merged ray (colour lookup)
  std::uint32_t flags;   ///< kHasReturn | kSkipFirst
};
constexpr std::uint32_t kHasReturn = 1;  // also update the 8 voxels around the return
constexpr std::uint32_t kSkipFirst = 2;  // the first cell belongs to the previous piece of the ray
constexpr float kChunk = 8.0f;           // [voxels]
// Returns are merged per cell of 1 / kMergeCells voxel. At one cell per voxel a lidar tracking against a 12 m
// local map (20 cm voxels, test CliTrackBounded) lost 13 cm at its first frame; 1.25 to 2 cells track as well
// as unmerged rays (bench/fusion/RESULTS.md).
constexpr double kMergeCells = 1.5;

/// Splits [t0, t1] (which holds `range`) into pieces of at most kChunk, the one holding the return centred on
/// it (so the voxels around the return and the band cells beside it are in one piece, and updated once).
template <typename Emit>
void SplitRay(float t0, float t1, float range, Emit&& emit) {
  const float half = 0.5f * kChunk;
  const float ea = std::max(t0, range - half), eb = std::min(t1, range + half);
  // Pieces in ray order; each later one skips its first cell, which the previous one ended on.
  std::uint32_t skip = 0;
  for (float a = t0; a < ea;) {
    const float b = std::min(ea, a + kChunk);
    emit(a, b, skip);
    skip = kSkipFirst;
    a = b;
  }
  emit(ea, eb, skip | kHasReturn);
  for (float a = eb; a < t1;) {
    const float b = std::min(t1, a + kChunk);
    emit(a, b, kSkipFirst);
    a = b;
  }
}

/// Key leaves are applied in blocks of 2^3 leaves (16^3 voxels), one block per task; a block writes the 4^3
/// leaves around it. Blocks whose indices agree in parity per axis are 2 blocks apart, so their neighbourhoods
/// never overlap: the 8 colours run one after another, the blocks of one colour in parallel without locks (8
/// colours, not the 27 of single leaves: each colour costs two barriers).
constexpr int kBlockMask = ~(2 * kLeafDim - 1);
inline int BlockColor(const openvdb::Coord& block) {
  return ((block.x() >> 4) & 1) * 4 + ((block.y() >> 4) & 1) * 2 + ((block.z() >> 4) & 1);
}

/// Leaves created while one colour is processed; inserted into the tree between colours (the tree is only read
/// while leaves are written).
struct NewLeaf {
  fusion_detail::PackedLeaf* leaf = nullptr;  // null: the packed leaf exists, only its colour leaf is new
  fusion_detail::ColorLeaf* color = nullptr;
  openvdb::Coord origin;
};

/// Entries of `created` holding the leaves a block's task created, by position in the block's 4^3 neighbourhood
/// (-1: none yet).
using BlockLeaves = std::array<std::int32_t, 64>;

struct ScanKernel {
  const Volume* volume = nullptr;
  const std::vector<Eigen::Vector3f>* colors = nullptr;  // per merged ray; null: no colour
  openvdb::Coord base;          // the sensor's voxel; ray coordinates are relative to it
  float origin[3] = {0, 0, 0};  // sensor position relative to base [voxels]
  float voxel = 0, trunc = 0, max_weight = 0;
  Weighting weighting = Weighting::kConstant;
  bool space_carving = false;
  VoxelCodec codec{1.0};
  std::int32_t background = 0;

  /// Applies `segs` (in ray order) to the 3^3 leaves around the leaf at `lo`. Returns the voxel updates;
  /// appends created leaves to `created` (those of this block's task, not yet in the tree, also to `local`)
  /// and the origins of updated leaves to `touched`.
  size_t Run(const openvdb::Coord& lo, const Segment* segs, size_t n, std::vector<NewLeaf>& created,
             BlockLeaves& local, std::vector<openvdb::Coord>& touched) const {
    // One instantiation per mode, so the per-voxel loop carries no mode branches.
    const bool linear = weighting == Weighting::kLinearDropoff;
    if (colors) return Apply<true, false, false>(lo, segs, n, created, local, touched);
    if (space_carving) return linear ? Apply<false, true, true>(lo, segs, n, created, local, touched)
                                     : Apply<false, true, false>(lo, segs, n, created, local, touched);
    return linear ? Apply<false, false, true>(lo, segs, n, created, local, touched)
                  : Apply<false, false, false>(lo, segs, n, created, local, touched);
  }

 private:
  struct Neighbourhood {
    std::array<fusion_detail::LeafView, 27> view{};
    std::array<std::uint32_t, 27> count{};
  };

  /// Slot (sx, sy, sz in {0, 1, 2}) of the neighbourhood of the leaf at `lo`: the existing leaf, a tile made a
  /// leaf, or a new leaf (recorded in `created`, inserted by CommitLeaves).
  __attribute__((noinline)) fusion_detail::LeafView Fetch(const openvdb::Coord& lo, int slot,
                                                          std::vector<NewLeaf>& created, BlockLeaves& local) const {
    const auto& tree = volume->grid().tree();
    const openvdb::Coord o(lo.x() + (slot / 9 - 1) * kLeafDim, lo.y() + ((slot / 3) % 3 - 1) * kLeafDim,
                           lo.z() + (slot % 3 - 1) * kLeafDim);
    fusion_detail::LeafRefs refs;
    refs.leaf = const_cast<fusion_detail::PackedLeaf*>(tree.probeConstLeaf(o));
    // A leaf this task created for an earlier key leaf of its block (the block's key leaves share neighbours):
    // `local` maps the block's 4^3 neighbourhood to entries of `created`.
    const int bx = (o.x() - (lo.x() & kBlockMask)) / kLeafDim + 1, by = (o.y() - (lo.y() & kBlockMask)) / kLeafDim + 1,
              bz = (o.z() - (lo.z() & kBlockMask)) / kLeafDim + 1;
    std::int32_t& mine = local[static_cast<size_t>(bx * 16 + by * 4 + bz)];
    if (mine >= 0) {
      const NewLeaf& f = created[static_cast<size_t>(mine)];
      if (f.leaf) refs.leaf = f.leaf;
      refs.color = f.color;
      return fusion_detail::MakeView(refs);
    }
    NewLeaf fresh;
    fresh.origin = o;
    if (!refs.leaf) {
      // An active tile (a loaded, pruned map) becomes a leaf holding its value.
      const bool tile_on = tree.isValueOn(o);
      refs.leaf = fresh.leaf = new fusion_detail::PackedLeaf(o, tile_on ? tree.getValue(o) : background, tile_on);
    }
    if (colors) {
      // A new packed leaf always gets a new colour leaf (replacing any stray one when inserted).
      if (!fresh.leaf) refs.color = const_cast<fusion_detail::ColorLeaf*>(volume->color()->tree().probeConstLeaf(o));
      if (!refs.color) refs.color = fresh.color = new fusion_detail::ColorLeaf(o, openvdb::Vec3f(0.0f), false);
    }
    if (fresh.leaf || fresh.color) {
      mine = static_cast<std::int32_t>(created.size());
      created.push_back(fresh);
    }
    return fusion_detail::MakeView(refs);
  }

  template <bool kColor, bool kCarve, bool kLinear>
  size_t Apply(const openvdb::Coord& lo, const Segment* segs, size_t n, std::vector<NewLeaf>& created,
               BlockLeaves& local, std::vector<openvdb::Coord>& touched) const {
    Neighbourhood nb;
    // Cells are addressed in the neighbourhood's frame, [0, 24)^3 with the leaf at `lo` in [8, 16)^3: the base
    // (sensor voxel) relative cells of the DDA plus `shift`; (cell / 8) is the slot per axis.
    const int shift[3] = {base.x() - lo.x() + kLeafDim, base.y() - lo.y() + kLeafDim, base.z() - lo.z() + kLeafDim};
    const VoxelCodec kcodec = codec;
    const float vs = voxel, tr = trunc, wmax = max_weight;
    // The sensor in the neighbourhood's frame (exact: integer shifts of a small base-relative position).
    const float ol[3] = {origin[0] + static_cast<float>(shift[0]), origin[1] + static_cast<float>(shift[1]),
                         origin[2] + static_cast<float>(shift[2])};
    size_t updates = 0;
    // along = (voxel centre - sensor) . dir; sdf = range - along.
    auto update = [&](const Segment& s, int x, int y, int z, float along) __attribute__((always_inline)) {
      float sdf = (s.range - along) * vs;
      if (sdf < -tr) return;
      if (sdf > tr) {
        if (!kCarve) return;  // beyond the band's front: only carving clears free space
        sdf = tr;
      }
      const float w = (kLinear ? fusion_detail::SampleWeight(Weighting::kLinearDropoff, sdf, tr) : 1.0f) * s.weight;
      if (kLinear && w <= 0.0f) return;
      const int slot = (x >> 3) * 9 + (y >> 3) * 3 + (z >> 3);
      fusion_detail::LeafView& leaf = nb.view[static_cast<size_t>(slot)];
      if (!leaf.value) leaf = Fetch(lo, slot, created, local);
      float rgb[3];
      if (kColor) {
        const Eigen::Vector3f& c = (*colors)[s.ray];
        rgb[0] = c.x(), rgb[1] = c.y(), rgb[2] = c.z();
      }
      fusion_detail::UpdateVoxel(leaf, kcodec, static_cast<openvdb::Index>(((x & 7) << 6) | ((y & 7) << 3) | (z & 7)),
                                 sdf, w, wmax, kColor ? rgb : nullptr);
      ++nb.count[static_cast<size_t>(slot)];
      ++updates;
    };
    for (size_t i = 0; i < n; ++i) {
      const Segment& s = segs[i];
      // DDA in base-relative coordinates (so consecutive pieces of a ray agree on their shared cell), cells
      // shifted by half a voxel so that cell == voxel.
      const float a[3] = {origin[0] + s.ta * s.dir[0] + 0.5f, origin[1] + s.ta * s.dir[1] + 0.5f,
                          origin[2] + s.ta * s.dir[2] + 0.5f};
      const float b[3] = {origin[0] + s.tb * s.dir[0] + 0.5f, origin[1] + s.tb * s.dir[1] + 0.5f,
                          origin[2] + s.tb * s.dir[2] + 0.5f};
      const float along0 = -(ol[0] * s.dir[0] + ol[1] * s.dir[1] + ol[2] * s.dir[2]);
      const bool has_return = (s.flags & kHasReturn) != 0;
      const int ex = FloorInt(ol[0] + s.range * s.dir[0]), ey = FloorInt(ol[1] + s.range * s.dir[1]),
                ez = FloorInt(ol[2] + s.range * s.dir[2]);
      unsigned corners_seen = 0;  // bit c: corner voxel c of the return was on the band
      bool first = (s.flags & kSkipFirst) != 0;
      ForEachCell(a, b, shift, s.dir, along0, [&](int x, int y, int z, float along) __attribute__((always_inline)) {
        if (first) {
          first = false;
          return;
        }
        update(s, x, y, z, along);
        const auto dx = static_cast<unsigned>(x - ex), dy = static_cast<unsigned>(y - ey),
                   dz = static_cast<unsigned>(z - ez);
        if ((dx | dy | dz) <= 1u) corners_seen |= 1u << (dx | (dy << 1) | (dz << 2));
      });
      // The 8 voxels the SDF at the return is interpolated from, so every return is observed by its cell.
      if (has_return) {
        const float along_e = along0 + ex * s.dir[0] + ey * s.dir[1] + ez * s.dir[2];
        for (int c = 0; c < 8; ++c) {
          if (corners_seen & (1u << c)) continue;
          const int cx = c & 1, cy = (c >> 1) & 1, cz = (c >> 2) & 1;
          update(s, ex + cx, ey + cy, ez + cz, along_e + cx * s.dir[0] + cy * s.dir[1] + cz * s.dir[2]);
        }
      }
    }
    for (size_t slot = 0; slot < 27; ++slot) {
      if (!nb.view[slot].value) continue;
      fusion_detail::SyncMasks(nb.view[slot]);
      if (nb.count[slot] > 0)
        touched.emplace_back(lo.x() + (static_cast<int>(slot) / 9 - 1) * kLeafDim,
                             lo.y() + ((static_cast<int>(slot) / 3) % 3 - 1) * kLeafDim,
                             lo.z() + (static_cast<int>(slot) % 3 - 1) * kLeafDim);
    }
    return updates;
  }
};

/// Owner (0 .. parts-1) of a merge cell or a block: the thread that merges its returns (pass 0b) or buckets its
/// pieces (pass 2). Ownership by position keeps each result a function of the positions alone.
inline unsigned HashClass(const openvdb::Coord& c, unsigned parts) {
  if (parts <= 1) return 0;
  const auto h = static_cast<std::uint32_t>(c.x()) * 73856093u ^ static_cast<std::uint32_t>(c.y()) * 19349663u ^
                 static_cast<std::uint32_t>(c.z()) * 83492791u;
  return (h >> 16) % parts;
}

/// The merged rays of the cells of one hash class, in order of their first return. Cache-line aligned: each
/// thread fills its own.
struct alignas(64) Merged {
  fusion_detail::VoxelIndex index;
  std::vector<Eigen::Vector3d> sum;    // sum of the returns, sensor frame [m]
  std::vector<float> count;            // returns merged
  std::vector<Eigen::Vector3f> color;  // colour sum
  std::vector<std::uint32_t> first;    // index of the first return (increasing)
};

constexpr int kInvalid = std::numeric_limits<int>::min();  // x of the key of a skipped return

/// Pass 0b for class `me`: merges its returns per merge cell, in point order. With one class that is every valid
/// return; else lists[t][me] (t < parts, the threads of pass 0a, in point order). Returns the returns merged.
/// (Every owner reading all keys and skipping the others' costs 3 % fewer instructions in passes 0-2 but more
/// CPU time at 2 threads: bench/fusion/RESULTS.md.)
size_t MergeClass(const PointCloud& points, const std::vector<openvdb::Coord>& key,
                  const std::vector<std::vector<std::vector<std::uint32_t>>>& lists, unsigned parts, unsigned me,
                  bool color, Merged& m) {
  size_t own = 0;
  const auto merge = [&](std::uint32_t i) {
    const std::uint32_t id = m.index.Insert(key[i]);
    const Eigen::Vector3d& p = points.points[i];
    ++own;
    if (id == m.sum.size()) {
      m.sum.push_back(p), m.count.push_back(1.0f), m.first.push_back(i);
      if (color) m.color.push_back(points.colors[i]);
    } else {
      m.sum[id] += p, m.count[id] += 1.0f;
      if (color) m.color[id] += points.colors[i];
    }
  };
  if (parts == 1) {  // one owner: no lists were made
    m.index = fusion_detail::VoxelIndex(key.size() / 2 + 64);
    for (size_t i = 0; i < key.size(); ++i)
      if (key[i].x() != kInvalid) merge(static_cast<std::uint32_t>(i));
    return own;
  }
  size_t listed = 0;
  for (unsigned t = 0; t < parts; ++t) listed += lists[t][me].size();
  m.index = fusion_detail::VoxelIndex(listed / 2 + 64);
  for (unsigned t = 0; t < parts; ++t)
    for (std::uint32_t i : lists[t][me]) merge(i);
  return own;
}

/// Pieces one thread cut in pass 1, in ray order, keyed by the leaf of their midpoint.
struct PieceList {
  std::vector<Segment> segs;
  std::vector<openvdb::Coord> keys;
};

/// What pass 1 needs to cut a merged ray into pieces.
struct RayFrame {
  Eigen::Matrix3d R;           // sensor to world rotation
  double inv_vs = 0, trunc_vox = 0;
  float t_start_carve = 0;     // [voxels]
  bool space_carving = false;
  openvdb::Coord base;         // the sensor's voxel
  float o_f[3] = {0, 0, 0};    // sensor position relative to base [voxels]
};

/// Pass 1 for one merged ray (mean `p` of `weight` returns, sensor frame): its pieces go to out[c], c the hash
/// class of their key leaf's block.
void CutRay(const RayFrame& f, const Eigen::Vector3d& p, float weight, std::uint32_t ray, unsigned parts,
            std::vector<PieceList>& out) {
  const double r = p.norm();
  if (!(r > 0.0)) return;  // returns on both sides of the sensor's voxel averaging to it: no direction
  const Eigen::Vector3d dir = f.R * (p / r);
  Segment s;
  for (int k = 0; k < 3; ++k) s.dir[k] = static_cast<float>(dir[k]);
  s.range = static_cast<float>(r * f.inv_vs);
  s.weight = weight;
  s.ray = ray;
  // The mean of returns beyond min_range can lie a little nearer: the carved interval still starts at the latest
  // at the return.
  const float t0 = f.space_carving ? std::min(f.t_start_carve, s.range)
                                   : std::max(0.0f, static_cast<float>(r * f.inv_vs - f.trunc_vox));
  const float t1 = static_cast<float>(r * f.inv_vs + f.trunc_vox);
  SplitRay(t0, t1, s.range, [&](float ta, float tb, std::uint32_t flags) {
    s.ta = ta, s.tb = tb, s.flags = flags;
    const float tm = 0.5f * (ta + tb);
    const openvdb::Coord leaf((f.base.x() + FloorInt(f.o_f[0] + tm * s.dir[0] + 0.5f)) & ~(kLeafDim - 1),
                              (f.base.y() + FloorInt(f.o_f[1] + tm * s.dir[1] + 0.5f)) & ~(kLeafDim - 1),
                              (f.base.z() + FloorInt(f.o_f[2] + tm * s.dir[2] + 0.5f)) & ~(kLeafDim - 1));
    PieceList& l = out[HashClass(openvdb::Coord(leaf.x() & kBlockMask, leaf.y() & kBlockMask, leaf.z() & kBlockMask),
                                 parts)];
    l.segs.push_back(s);
    l.keys.push_back(leaf);
  });
}

/// Pass 1 for the rays whose first return lies in [lo, hi): in that order (a merge of the classes' lists, each
/// in point order), so consecutive chunks give all rays in order. `colors` (may be null): mean colour per ray.
void CutRays(const RayFrame& f, const std::vector<Merged>& part, unsigned parts, size_t lo, size_t hi,
             std::vector<Eigen::Vector3f>* colors, std::vector<PieceList>& out) {
  out.resize(parts);
  std::vector<size_t> next(parts), end(parts);
  for (unsigned c = 0; c < parts; ++c) {
    const auto& first = part[c].first;
    next[c] = static_cast<size_t>(std::lower_bound(first.begin(), first.end(), lo) - first.begin());
    end[c] = static_cast<size_t>(std::lower_bound(first.begin(), first.end(), hi) - first.begin());
  }
  while (true) {
    unsigned best = parts;
    for (unsigned c = 0; c < parts; ++c)
      if (next[c] < end[c] && (best == parts || part[c].first[next[c]] < part[best].first[next[best]])) best = c;
    if (best == parts) return;
    const Merged& m = part[best];
    const size_t id = next[best]++;
    const float weight = m.count[id];
    if (colors) (*colors)[m.first[id]] = m.color[id] / weight;
    CutRay(f, m.sum[id] / static_cast<double>(weight), weight, m.first[id], parts, out);
  }
}

/// The pieces of the blocks of one hash class, bucketed for pass 3 (cache-line aligned: filled by its owner).
struct alignas(64) ClassBuckets {
  std::vector<openvdb::Coord> origins;                 // key leaves by id (first-touch order)
  std::vector<std::uint32_t> start;                    // key leaf l's pieces: ordered[start[l], start[l + 1])
  std::vector<Segment> ordered;                        // pieces by key leaf, each leaf's in ray order
  std::vector<std::uint32_t> block_start;              // block b's key leaves: leaves[block_start[b], ...[b + 1])
  std::vector<std::uint32_t> leaves;                   // key leaves by block, in a fixed order within a block
  std::vector<openvdb::Coord> blocks;                  // block origins
};

/// Counting-sort offsets: items with key k go to [start[k], start[k + 1]), keys in [0, n_keys).
std::vector<std::uint32_t> Offsets(const std::vector<std::uint32_t>& key_of, size_t n_keys) {
  std::vector<std::uint32_t> start(n_keys + 1, 0);
  for (std::uint32_t k : key_of) ++start[k + 1];
  for (size_t k = 0; k < n_keys; ++k) start[k + 1] += start[k];
  return start;
}

/// Pass 2 for class `me`: dense ids for its key leaves, their pieces in ray order (lists[t][me], t < parts, the
/// threads of pass 1, which cut rays in order), the leaves grouped by block. Frees the lists it read.
void BucketClass(std::vector<std::vector<PieceList>>& all, unsigned parts, unsigned me, ClassBuckets& out) {
  size_t total = 0;
  for (unsigned t = 0; t < parts; ++t) total += all[t][me].segs.size();
  fusion_detail::LeafIndex index(total / 8 + 64);
  std::vector<std::uint32_t> leaf_of(total);
  {
    size_t q = 0;
    openvdb::Coord last = openvdb::Coord::max();
    std::uint32_t last_id = 0;
    for (unsigned t = 0; t < parts; ++t)
      for (const openvdb::Coord& key : all[t][me].keys) {
        if (key != last) last = key, last_id = index.Insert(key);
        leaf_of[q++] = last_id;
      }
  }
  out.origins = index.TakeOrigins();
  const size_t n_leaves = out.origins.size();
  out.start = Offsets(leaf_of, n_leaves);
  out.ordered.resize(total);
  {
    std::vector<std::uint32_t> next(out.start.begin(), out.start.end() - 1);
    size_t q = 0;
    for (unsigned t = 0; t < parts; ++t) {
      for (const Segment& s : all[t][me].segs) out.ordered[next[leaf_of[q++]]++] = s;
      all[t][me] = PieceList();
    }
  }
  // Key leaves grouped by block (blocks in first-touch order).
  fusion_detail::CoordIndex<4> blocks(n_leaves / 4 + 64);
  std::vector<std::uint32_t> block_of(n_leaves);
  for (size_t l = 0; l < n_leaves; ++l) {
    const openvdb::Coord& o = out.origins[l];
    block_of[l] = blocks.Insert(openvdb::Coord(o.x() & kBlockMask, o.y() & kBlockMask, o.z() & kBlockMask));
  }
  out.blocks = blocks.TakeOrigins();
  out.block_start = Offsets(block_of, out.blocks.size());
  out.leaves.resize(n_leaves);
  {
    std::vector<std::uint32_t> next(out.block_start.begin(), out.block_start.end() - 1);
    for (std::uint32_t l = 0; l < n_leaves; ++l) out.leaves[next[block_of[l]]++] = l;
  }
  // A block's key leaves in a fixed order by their position in it, not by first touch: the order in which
  // overlapping neighbourhoods update a voxel then depends on geometry alone, so a scan cut to a region (a
  // distributed tile) rounds its voxels exactly as the whole scan does.
  const auto position = [&](std::uint32_t l) {
    const openvdb::Coord& o = out.origins[l];
    return ((o.x() >> 3) & 1) * 4 + ((o.y() >> 3) & 1) * 2 + ((o.z() >> 3) & 1);
  };
  for (size_t b = 0; b < out.blocks.size(); ++b)
    std::sort(out.leaves.begin() + out.block_start[b], out.leaves.begin() + out.block_start[b + 1],
              [&](std::uint32_t p, std::uint32_t q) { return position(p) < position(q); });
}

/// Inserts the leaves created by one colour that received an active voxel; frees the rest. Serial.
void CommitLeaves(Volume& volume, std::vector<NewLeaf>& created) {
  auto& tree = volume.grid().tree();
  for (NewLeaf& f : created) {
    const bool keep = f.leaf ? !f.leaf->getValueMask().isOff() : true;
    if (f.leaf) {
      if (keep) tree.addLeaf(f.leaf);
      else delete f.leaf;
    }
    if (f.color) {
      if (keep) volume.color()->tree().addLeaf(f.color);
      else delete f.color;
    }
  }
  created.clear();
}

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
  const Eigen::Vector3d o_idx = T_world_sensor.translation() * inv_vs;
  RayFrame frame;
  frame.R = T_world_sensor.linear();
  frame.inv_vs = inv_vs;
  frame.trunc_vox = volume.truncation_m() * inv_vs;
  frame.t_start_carve = static_cast<float>(config.min_range_m * inv_vs);
  frame.space_carving = config.space_carving;
  frame.base = openvdb::Coord(FloorInt(o_idx.x()), FloorInt(o_idx.y()), FloorInt(o_idx.z()));
  const Eigen::Vector3d o_rel = o_idx - Eigen::Vector3d(frame.base.x(), frame.base.y(), frame.base.z());
  for (int k = 0; k < 3; ++k) frame.o_f[k] = static_cast<float>(o_rel[k]);
  // Everything a ray may touch (band, corners, leaf rounding) must stay inside the index range.
  const auto reach = [&](double far) { return far + volume.truncation_m() + 2.0 * kLeafDim * vs; };
  const auto reach_ok = [&](double far) {
    const Eigen::Vector3d o = T_world_sensor.translation();
    return fusion_detail::InRange(o + Eigen::Vector3d::Constant(reach(far)), inv_vs) &&
           fusion_detail::InRange(o - Eigen::Vector3d::Constant(reach(far)), inv_vs);
  };

  // Passes 0-2 touch only this call's buffers (the volume is written from pass 3 on), in one parallel region.
  // Work is owned by a hash of the position (merge cell in 0b, block in 2) and every list is read in point or
  // ray order, so no result depends on the thread count.
  const long long n = static_cast<long long>(points_sensor.size());
  const bool color = config.integrate_color;
  std::vector<openvdb::Coord> key(static_cast<size_t>(n));
  const auto n_threads = static_cast<size_t>(threads);
  std::vector<std::vector<std::vector<std::uint32_t>>> cell_points(n_threads);  // [thread][class] valid returns
  std::vector<Merged> part(n_threads);
  std::vector<std::vector<PieceList>> pieces(n_threads);  // [thread][class]
  std::vector<ClassBuckets> buckets(n_threads);
  std::vector<double> far_of(n_threads, 0.0);
  std::vector<Eigen::Vector3f> colors(color ? static_cast<size_t>(n) : 0);  // mean colour per ray (first return)
  unsigned n_classes = 1;
  double far = 0.0;
  size_t merged_points = 0;
#pragma omp parallel num_threads(threads) reduction(+ : merged_points)
  {
    const auto me = static_cast<unsigned>(omp_get_thread_num());
    const auto parts = static_cast<unsigned>(omp_get_num_threads());
    if (me == 0) n_classes = parts;
    // Pass 0a: the merge cell of every valid return (finite, range > 0 and within the limits), listed by the
    // cell's owner, and the farthest range.
    auto& mine = cell_points[me];
    mine.resize(parts);
    double my_far = 0.0;
#pragma omp for schedule(static) nowait
    for (long long i = 0; i < n; ++i) {
      const Eigen::Vector3d& p = points_sensor.points[static_cast<size_t>(i)];
      const double r = p.norm();
      openvdb::Coord& c = key[static_cast<size_t>(i)];
      c.x() = kInvalid;
      if (!p.allFinite() || !(r > 0.0 && r >= config.min_range_m && r <= config.max_range_m)) continue;  // r = 0: no direction
      my_far = std::max(my_far, r);
      const Eigen::Vector3d e = (o_idx + frame.R * p * inv_vs) * kMergeCells;
      if (e.cwiseAbs().maxCoeff() >= fusion_detail::kMaxIndex) continue;
      c = openvdb::Coord(FloorInt(e.x() + 0.5), FloorInt(e.y() + 0.5), FloorInt(e.z() + 0.5));
      if (parts > 1) mine[HashClass(c, parts)].push_back(static_cast<std::uint32_t>(i));
    }
    far_of[me] = my_far;
#pragma omp barrier
    // Every thread sees the same maximum, so all skip the rest alike when the scan is out of range.
    const double far_all = *std::max_element(far_of.begin(), far_of.begin() + parts);
    if (me == 0) far = far_all;
    if (reach_ok(far_all)) {
      // Pass 0b: the returns ending in one merge cell (2/3 of a voxel) become one ray to their mean, weighted by
      // their count. Near a spinning lidar most returns share their cell (the pair log: 1.9 per cell at 5 cm,
      // 3.1 at 10 cm) and a ray's band costs the same whatever its weight.
      merged_points += MergeClass(points_sensor, key, cell_points, parts, me, color, part[me]);
#pragma omp barrier
      // Pass 1 (one chunk of the returns per thread): the rays, cut into pieces keyed by leaf.
      const auto n_points = static_cast<size_t>(n);
      CutRays(frame, part, parts, n_points * me / parts, n_points * (me + 1) / parts, color ? &colors : nullptr,
              pieces[me]);
#pragma omp barrier
      // Pass 2: each block's pieces bucketed by key leaf, by the block's owner.
      BucketClass(pieces, parts, me, buckets[me]);
    }
  }
  Require(reach_ok(far), fn + ": the scan (up to " + std::to_string(reach(far)) +
                             " m from the sensor) reaches beyond the volume's index range");
  IntegrationStats stats;
  stats.points = merged_points;
  if (stats.points == 0) return stats;
  // Blocks by colour, as (class, block).
  std::array<std::vector<std::pair<std::uint32_t, std::uint32_t>>, 8> by_color;
  for (std::uint32_t c = 0; c < n_classes; ++c)
    for (std::uint32_t b = 0; b < buckets[c].blocks.size(); ++b)
      by_color[static_cast<size_t>(BlockColor(buckets[c].blocks[b]))].emplace_back(c, b);

  // Pass 3 (parallel within a colour): each block's key leaves apply their pieces to their 3^3 neighbourhoods;
  // new leaves are inserted between colours.
  if (color) volume.EnableColor();
  ScanKernel k;
  k.volume = &volume;
  k.colors = color ? &colors : nullptr;
  k.base = frame.base;
  for (int i = 0; i < 3; ++i) k.origin[i] = frame.o_f[i];
  k.voxel = static_cast<float>(vs);
  k.trunc = static_cast<float>(volume.truncation_m());
  k.max_weight = config.max_weight;
  k.weighting = config.weighting;
  k.space_carving = config.space_carving;
  k.codec = volume.codec();
  k.background = volume.grid().background();
  // Per thread: leaves created in the current colour, origins of the leaves updated (cache-line aligned).
  struct alignas(64) ThreadLeaves {
    std::vector<NewLeaf> created;
    std::vector<openvdb::Coord> touched;
  };
  std::vector<ThreadLeaves> own(n_threads);
  unsigned finished = 0;  // threads done with the current colour
  size_t updates = 0, distinct = 0;
#pragma omp parallel num_threads(threads) reduction(+ : updates, distinct)
  {
    const auto me = static_cast<unsigned>(omp_get_thread_num());
    const auto parts = static_cast<unsigned>(omp_get_num_threads());
    for (const auto& color_blocks : by_color) {
      const long long m = static_cast<long long>(color_blocks.size());
#pragma omp for schedule(dynamic, 1) nowait
      for (long long j = 0; j < m; ++j) {
        const ClassBuckets& cb = buckets[color_blocks[static_cast<size_t>(j)].first];
        const std::uint32_t b = color_blocks[static_cast<size_t>(j)].second;
        BlockLeaves local;
        local.fill(-1);
        for (std::uint32_t q = cb.block_start[b]; q < cb.block_start[b + 1]; ++q) {
          const std::uint32_t l = cb.leaves[q];
          updates += k.Run(cb.origins[l], cb.ordered.data() + cb.start[l], cb.start[l + 1] - cb.start[l],
                           own[me].created, local, own[me].touched);
        }
      }
      // The last thread to finish the colour inserts the new leaves while the others wait: one barrier per
      // colour instead of two (the loop's and the insertion's).
      unsigned done;
#pragma omp atomic capture seq_cst
      done = ++finished;
      if (done == parts) {
        for (ThreadLeaves& t : own) CommitLeaves(volume, t.created);
        finished = 0;
      }
#pragma omp barrier
    }
    // The leaves updated at least once, each counted by its owner (a hash set: cheaper than sorting).
    fusion_detail::LeafIndex seen(own[me].touched.size() / 2 + 64);
    for (const ThreadLeaves& t : own)
      for (const openvdb::Coord& o : t.touched)
        if (HashClass(o, parts) == me) seen.Insert(o);
    distinct += seen.origins().size();
  }
  stats.voxel_updates = updates;
  stats.leaves_touched = distinct;
  return stats;
}

}  // namespace voxfuse
