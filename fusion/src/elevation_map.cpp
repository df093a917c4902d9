#include <voxfuse/fusion/elevation_map.hpp>

#include "elevation_map_writer.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace voxfuse {

using internal::kSkipKey;
using internal::PackedCoord;

ElevationMap::ElevationMap(const ElevationMapConfig& config) : config_(config) {
  Require(std::isfinite(config.cell_size_m) && config.cell_size_m > 0.0,
          "ElevationMapConfig.cell_size_m must be positive and finite");
  if (config.origin_world) Require(config.origin_world->allFinite(), "ElevationMapConfig.origin_world must be finite");
  openvdb::initialize();
  index_ = openvdb::Int32Grid::create(-1);
}

ElevationMap::ElevationMap(const ElevationMap& other)
    : config_(other.config_), index_(other.index_->deepCopy()), cells_(other.cells_), keys_(other.keys_) {}

ElevationMap& ElevationMap::operator=(const ElevationMap& other) {
  if (this != &other) {
    config_ = other.config_;
    index_ = other.index_->deepCopy();
    cells_ = other.cells_;
    keys_ = other.keys_;
  }
  return *this;
}

void ElevationMap::SetOrigin(const Eigen::Vector3d& origin_world) {
  Require(cells_.empty(), "ElevationMap::SetOrigin: the origin cannot move once cells exist");
  Require(origin_world.allFinite(), "ElevationMap::SetOrigin: origin must be finite");
  config_.origin_world = origin_world;
}

std::optional<CellKey> ElevationMap::CellOfLocal(double x_local_m, double y_local_m) const {
  const double fi = std::floor(x_local_m / config_.cell_size_m);
  const double fj = std::floor(y_local_m / config_.cell_size_m);
  constexpr double kLimit = 1 << 30;  // keeps PackedCoord and neighbour arithmetic far from overflow
  if (!(std::abs(fi) < kLimit && std::abs(fj) < kLimit)) return std::nullopt;
  return CellKey{static_cast<std::int32_t>(fi), static_cast<std::int32_t>(fj)};
}

Eigen::Vector2d ElevationMap::CellCenterWorld(const CellKey& key) const {
  const Eigen::Vector3d o = origin_world();
  return {o.x() + (key.i + 0.5) * config_.cell_size_m, o.y() + (key.j + 0.5) * config_.cell_size_m};
}

std::int32_t ElevationMap::IndexOf(const CellKey& key) const { return index_->tree().getValue(PackedCoord(key)); }

const ElevationCell* ElevationMap::Find(const CellKey& key) const {
  const std::int32_t k = IndexOf(key);
  return k < 0 ? nullptr : &cells_[static_cast<size_t>(k)];
}

std::optional<double> ElevationMap::ElevationWorld(const CellKey& key) const {
  const ElevationCell* cell = Find(key);
  if (!cell || cell->count == 0) return std::nullopt;
  return origin_world().z() + static_cast<double>(cell->mean_m);
}

std::optional<double> ElevationMap::SampleWorld(double x_world, double y_world) const {
  const Eigen::Vector3d o = origin_world();
  const double u = (x_world - o.x()) / config_.cell_size_m - 0.5;  // continuous index of cell centres
  const double v = (y_world - o.y()) / config_.cell_size_m - 0.5;
  const auto own = CellOfLocal(x_world - o.x(), y_world - o.y());
  if (!own) return std::nullopt;
  const auto center = ElevationWorld(*own);
  if (!center) return std::nullopt;
  const double fu = std::floor(u), fv = std::floor(v);
  const auto i0 = static_cast<std::int32_t>(fu), j0 = static_cast<std::int32_t>(fv);
  double h[4];
  for (int c = 0; c < 4; ++c) {
    const auto e = ElevationWorld({i0 + (c & 1), j0 + (c >> 1)});
    if (!e) return center;
    h[c] = *e;
  }
  const double a = u - fu, b = v - fv;
  return (1 - b) * ((1 - a) * h[0] + a * h[1]) + b * ((1 - a) * h[2] + a * h[3]);
}

CellBounds ElevationMap::Bounds() const {
  CellBounds b;
  if (keys_.empty()) return b;
  b.i_min = b.i_max = keys_[0].i;
  b.j_min = b.j_max = keys_[0].j;
  for (const CellKey& k : keys_) {
    b.i_min = std::min(b.i_min, k.i);
    b.i_max = std::max(b.i_max, k.i);
    b.j_min = std::min(b.j_min, k.j);
    b.j_max = std::max(b.j_max, k.j);
  }
  return b;
}

size_t ElevationMap::MemoryBytes() const {
  return cells_.capacity() * sizeof(ElevationCell) + keys_.capacity() * sizeof(CellKey) + index_->memUsage();
}

namespace internal {

std::int32_t ElevationMapWriter::FindOrInsert(const CellKey& key) const {
  const openvdb::Coord c = PackedCoord(key);
  std::int32_t k = map_.index_->tree().getValue(c);
  if (k >= 0) return k;
  Require(map_.cells_.size() < static_cast<size_t>(std::numeric_limits<std::int32_t>::max()),
          "ElevationMap: more than 2^31 cells");
  k = static_cast<std::int32_t>(map_.cells_.size());
  map_.index_->tree().setValue(c, k);
  map_.cells_.emplace_back();
  map_.keys_.push_back(key);
  return k;
}

size_t ElevationMapWriter::FindOrInsertMany(const std::vector<CellKey>& keys, std::vector<std::int32_t>& positions,
                                            int num_threads) const {
  const std::int64_t n = static_cast<std::int64_t>(keys.size());
  positions.resize(keys.size());
  const int threads = ThreadCount(num_threads);
#pragma omp parallel num_threads(threads)
  {
    auto accessor = map_.index_->getConstAccessor();  // one cached accessor per thread
#pragma omp for schedule(static)
    for (std::int64_t q = 0; q < n; ++q)
      positions[q] = keys[q].i == kSkipKey ? -1 : accessor.getValue(PackedCoord(keys[q]));
  }
  size_t created = 0;
  auto accessor = map_.index_->getAccessor();
  for (std::int64_t q = 0; q < n; ++q) {
    if (positions[q] >= 0 || keys[q].i == kSkipKey) continue;
    if (q > 0 && keys[q] == keys[q - 1]) {  // scans are coherent: runs of one new cell skip the tree
      positions[q] = positions[q - 1];
      continue;
    }
    const openvdb::Coord c = PackedCoord(keys[q]);
    std::int32_t k = accessor.getValue(c);  // a duplicate key in `keys` may have been inserted just now
    if (k < 0) {
      k = static_cast<std::int32_t>(map_.cells_.size());
      accessor.setValue(c, k);
      map_.cells_.emplace_back();
      map_.keys_.push_back(keys[q]);
      ++created;
    }
    positions[q] = k;
  }
  return created;
}

}  // namespace internal
}  // namespace voxfuse
