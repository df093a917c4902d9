// Fusion-internal write access to an ElevationMap: the public header offers read access only.
#pragma once

#include <voxfuse/fusion/elevation_map.hpp>

#include <cstdint>
#include <limits>
#include <vector>

namespace voxfuse::internal {

/// CellKey::i of an entry FindOrInsertMany() skips; IntegrateCloud() keeps real keys below 2^30 in magnitude.
inline constexpr std::int32_t kSkipKey = std::numeric_limits<std::int32_t>::min();

/// Where (i, j) lives in the map's index tree: one leaf packs 8 x 64 cells (i fastest in x, j split over y and z),
/// so every leaf is fully usable by a 2D map.
inline openvdb::Coord PackedCoord(const CellKey& key) {
  // j = 64 q + 8 r + s (floor division; arithmetic shifts): y = 8 q + s, z = r.
  return openvdb::Coord(key.i, (key.j >> 6) * 8 + (key.j & 7), (key.j >> 3) & 7);
}

/// The writers of fusion (IntegrateCloud, ElevationMapFromGrids) reach the map's storage through this view.
class ElevationMapWriter {
 public:
  explicit ElevationMapWriter(ElevationMap& map) : map_(map) {}

  /// The cell array, parallel to map.keys(); its size changes only through FindOrInsert*.
  std::vector<ElevationCell>& cells() const { return map_.cells_; }
  /// Position of (i, j) in cells(), inserting an empty cell (count 0) when absent.
  /// @throw voxfuse::Error beyond 2^31 - 1 cells.
  std::int32_t FindOrInsert(const CellKey& key) const;
  /// Positions of many keys (parallel look-up, then serial insertion of the new ones in key order, so positions
  /// do not depend on the thread count). A key with i == kSkipKey gets position -1 and is not inserted.
  /// Returns the number of cells created. `num_threads` 0 = OpenMP default.
  size_t FindOrInsertMany(const std::vector<CellKey>& keys, std::vector<std::int32_t>& positions,
                          int num_threads) const;

 private:
  ElevationMap& map_;
};

}  // namespace voxfuse::internal
