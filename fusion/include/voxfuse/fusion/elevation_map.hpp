// A sparse 2.5D elevation map: cells (i, j) on an OpenVDB index tree that grows with the explored area.
#pragma once

#include <Eigen/Core>
#include <openvdb/openvdb.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace voxfuse {

/// Per-cell state. Heights are metres relative to the map's origin_world().z(), so they stay small (and
/// precise in float) even for georeferenced data with coordinates of millions of metres.
struct ElevationCell {
  float mean_m = 0.0f;       ///< fused elevation estimate [m, relative to origin z]
  float variance_m2 = 0.0f;  ///< Kalman posterior variance (noise model) or sample variance (Welford) [m^2]
  float min_m = 0.0f;        ///< lowest point seen, gated outliers included [m, relative to origin z]
  float max_m = 0.0f;        ///< highest point seen, gated outliers included [m, relative to origin z]
  std::uint32_t count = 0;   ///< points fused into mean/variance
  std::uint32_t gated = 0;   ///< points rejected by the Mahalanobis gate (they only moved min/max)
  double time_s = 0.0;       ///< timestamp of the last point that touched the cell [s]
};

/// Integer cell coordinates: cell (i, j) covers [ox + i c, ox + (i+1) c) x [oy + j c, oy + (j+1) c).
struct CellKey {
  std::int32_t i = 0;
  std::int32_t j = 0;
  bool operator==(const CellKey& o) const { return i == o.i && j == o.j; }
};

struct ElevationMapConfig {
  double cell_size_m = 0.1;  ///< edge of one square cell [m]
  /// Local origin in world coordinates (double). Unset: IntegrateCloud() picks the first point, snapped down to
  /// a multiple of the cell size in x and y and to a whole metre in z.
  std::optional<Eigen::Vector3d> origin_world;
  std::string units = "m";  ///< unit of world coordinates (written to GeoTIFF and map files)
};

/// Inclusive cell index bounds; empty when i_min > i_max.
struct CellBounds {
  std::int32_t i_min = 1, i_max = 0, j_min = 1, j_max = 0;
  bool empty() const { return i_min > i_max; }
};

namespace internal {
class ElevationMapWriter;  // fusion-internal write access (fusion/src/elevation_map_writer.hpp)
}

/// A map of observed cells. Users read it; it is written by IntegrateCloud() (elevation_integration.hpp),
/// DemFromVolume() (dem_from_volume.hpp) and ElevationMapFromGrids() (elevation_grids.hpp: grids that io reads).
/// Cells live in a dense array: cells()[q] is the cell at keys()[q], q in insertion order, and positions never
/// change once assigned. An OpenVDB index tree maps (i, j) to q at about 4 bytes per cell. Not thread-safe for
/// concurrent writes; const methods may run concurrently.
class ElevationMap {
 public:
  explicit ElevationMap(const ElevationMapConfig& config = {});
  ElevationMap(const ElevationMap& other);
  ElevationMap& operator=(const ElevationMap& other);
  ElevationMap(ElevationMap&&) noexcept = default;
  ElevationMap& operator=(ElevationMap&&) noexcept = default;

  const ElevationMapConfig& config() const { return config_; }
  double cell_size_m() const { return config_.cell_size_m; }
  bool has_origin() const { return config_.origin_world.has_value(); }
  /// Local origin; zero until set. @throw voxfuse::Error on SetOrigin() once cells exist.
  Eigen::Vector3d origin_world() const { return config_.origin_world.value_or(Eigen::Vector3d::Zero()); }
  void SetOrigin(const Eigen::Vector3d& origin_world);

  /// Cell holding a point given relative to the origin (floor division); nullopt beyond the int32 range.
  std::optional<CellKey> CellOfLocal(double x_local_m, double y_local_m) const;
  /// Cell centre in world coordinates (x, y).
  Eigen::Vector2d CellCenterWorld(const CellKey& key) const;

  /// Number of cells: those some point reached (count is 0 when every point of a cell was gated).
  size_t size() const { return cells_.size(); }
  bool empty() const { return cells_.empty(); }
  /// The cells, in insertion order; cells()[q] belongs to keys()[q].
  const std::vector<ElevationCell>& cells() const { return cells_; }
  /// The key of each cell, parallel to cells().
  const std::vector<CellKey>& keys() const { return keys_; }

  /// Position of (i, j) in cells(), or -1 when the cell does not exist.
  std::int32_t IndexOf(const CellKey& key) const;
  /// The cell at (i, j), or nullptr when it does not exist. Valid until the map is next written.
  const ElevationCell* Find(const CellKey& key) const;

  /// World elevation (origin z + mean) of an observed cell with count > 0.
  std::optional<double> ElevationWorld(const CellKey& key) const;
  /// Elevation at a world (x, y): bilinear between the four surrounding cell centres when all are observed,
  /// else the containing cell's mean; nullopt when that cell is unobserved.
  std::optional<double> SampleWorld(double x_world, double y_world) const;

  /// Inclusive bounds of keys(); empty() when the map has no cells.
  CellBounds Bounds() const;
  /// Bytes held: cell array, key array and the index tree.
  size_t MemoryBytes() const;

 private:
  friend class internal::ElevationMapWriter;
  ElevationMapConfig config_;
  openvdb::Int32Grid::Ptr index_;
  std::vector<ElevationCell> cells_;
  std::vector<CellKey> keys_;
};

}  // namespace voxfuse
