// Internal: the set of 8^3 leaves one integration call may write, shared by the depth and scan integrators.
#pragma once

#include <voxfuse/core/volume.hpp>
#include <voxfuse/fusion/integration_config.hpp>

#include <vector>

namespace voxfuse::fusion_detail {

using PackedLeaf = Volume::Leaf;
using ColorLeaf = openvdb::Vec3fGrid::TreeType::LeafNodeType;
constexpr int kLeafDim = static_cast<int>(PackedLeaf::DIM);  // 8

/// Floor of v / 8 for any sign: the leaf index of a voxel index.
inline int FloorDiv8(long long v) { return static_cast<int>(v >= 0 ? v / 8 : -((-v + 7) / 8)); }

/// Direct buffer access to one packed leaf and its colour leaf (may be null).
struct LeafRefs {
  PackedLeaf* leaf = nullptr;
  ColorLeaf* color = nullptr;
};

/// Leaves of a batch: existing ones are written in place; missing ones are allocated on first write (from any
/// thread, one slot per thread at a time) and inserted by Commit(), so no empty leaf is ever added to the tree.
class LeafBatch {
 public:
  /// `origins` unique (any order). Probes the existing leaves (read-only).
  LeafBatch(Volume& volume, std::vector<openvdb::Coord> origins, bool with_color);
  LeafBatch(const LeafBatch&) = delete;
  LeafBatch& operator=(const LeafBatch&) = delete;
  ~LeafBatch();

  size_t size() const { return origins_.size(); }
  const openvdb::Coord& origin(size_t i) const { return origins_[i]; }
  /// Leaf pointers of slot i, allocating background leaves if the volume has none there. Not thread-safe for
  /// the same slot; different slots may be acquired concurrently.
  LeafRefs Acquire(size_t i);
  /// Inserts the newly allocated leaves that received an active voxel; frees the rest. Serial.
  void Commit();

 private:
  struct Slot {
    LeafRefs refs;
    bool is_new = false;
  };
  Volume& volume_;
  std::vector<openvdb::Coord> origins_;
  std::vector<Slot> slots_;
  bool with_color_;
  std::int32_t background_;
};

/// Runs kernel.Run(batch, i) (returns its voxel updates) on every leaf in parallel, commits the batch and adds
/// the updates and the leaves updated at least once to `stats`. Leaves are disjoint, so any schedule gives the
/// same result.
template <typename Kernel>
void UpdateLeaves(LeafBatch& batch, const Kernel& kernel, int threads, IntegrationStats& stats) {
  size_t updates = 0, touched = 0;
  const long long n = static_cast<long long>(batch.size());
#pragma omp parallel for num_threads(threads) schedule(dynamic, 32) reduction(+ : updates, touched)
  for (long long i = 0; i < n; ++i) {
    const size_t u = kernel.Run(batch, static_cast<size_t>(i));
    updates += u;
    touched += u > 0 ? 1 : 0;
  }
  batch.Commit();
  stats.voxel_updates += updates;
  stats.leaves_touched += touched;
}

}  // namespace voxfuse::fusion_detail
