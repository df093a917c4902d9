#include <voxfuse/fusion/bounded_map.hpp>

#include <voxfuse/core/error.hpp>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace voxfuse {
namespace {

/// The keep-region in index units (voxel (i, j, k) is centred at index point (i, j, k)).
struct Ball {
  Eigen::Vector3d centre;
  double radius_squared;
};

/// True when the node box of `dim` voxels from `origin`, voxel extents included ([origin - 0.5, origin + dim -
/// 0.5] per axis), lies entirely outside the ball: its nearest point is farther than the radius.
bool Beyond(const openvdb::Coord& origin, openvdb::Index dim, const Ball& ball) {
  double d2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double lo = origin[a] - 0.5, hi = origin[a] + static_cast<double>(dim) - 0.5, c = ball.centre[a];
    const double gap = c < lo ? lo - c : (c > hi ? c - hi : 0.0);
    d2 += gap * gap;
  }
  return d2 > ball.radius_squared;
}

struct TreeCounts {
  size_t leaves = 0, voxels = 0, nodes = 0;
};

/// Internal nodes in a subtree (the node itself included; 0 for a leaf).
template <typename NodeT>
size_t InternalNodeCount(const NodeT& node) {
  if constexpr (NodeT::LEVEL == 0) {
    return 0;
  } else {
    size_t n = 1;
    if constexpr (NodeT::LEVEL > 1)
      for (auto it = node.cbeginChildOn(); it; ++it) n += InternalNodeCount(*it);
    return n;
  }
}

/// Adds a whole subtree (about to be deleted) to the counts; active tiles count as their voxels.
template <typename NodeT>
void CountSubtree(const NodeT& node, TreeCounts& counts) {
  if constexpr (NodeT::LEVEL == 0) {
    ++counts.leaves;
  } else {
    counts.leaves += node.leafCount();
  }
  counts.voxels += static_cast<size_t>(node.onVoxelCount());
  counts.nodes += InternalNodeCount(node);
}

/// True when an internal node holds nothing but inactive background tiles: it reads exactly like the background
/// tile that replaces it, so freeing it changes no value and no active state.
template <typename NodeT>
bool IsEmptyNode(const NodeT& node, const typename NodeT::ValueType& background) {
  if (!node.isChildMaskOff() || !node.isValueMaskOff()) return false;
  for (auto it = node.cbeginValueAll(); it; ++it)
    if (!(*it == background)) return false;
  return true;
}

/// Deletes the children of an internal node that lie beyond the ball, recursing into the others; returns true
/// when the node is left empty (IsEmptyNode), so the caller frees it too.
template <typename NodeT>
bool EvictInNode(NodeT& node, const Ball& ball, const typename NodeT::ValueType& background, TreeCounts& counts) {
  using ChildT = typename NodeT::ChildNodeType;
  std::vector<openvdb::Index> drop;  // offsets, applied after the walk so the iterator never sees a freed child
  for (auto it = node.beginChildOn(); it; ++it) {
    ChildT& child = *it;
    if (Beyond(child.origin(), ChildT::DIM, ball)) {
      CountSubtree(child, counts);
      drop.push_back(it.pos());
    } else if constexpr (ChildT::LEVEL > 0) {
      if (EvictInNode(child, ball, background, counts)) {
        ++counts.nodes;
        drop.push_back(it.pos());
      }
    }
  }
  for (const openvdb::Index n : drop) node.addTile(n, background, false);  // frees the child
  return IsEmptyNode(node, background);
}

template <typename TreeT>
TreeCounts EvictTree(TreeT& tree, const Ball& ball) {
  using RootT = typename TreeT::RootNodeType;
  using TopT = typename RootT::ChildNodeType;
  TreeCounts counts;
  const typename TreeT::ValueType background = tree.background();
  RootT& root = tree.root();
  std::vector<openvdb::Coord> drop;
  for (auto it = root.beginChildOn(); it; ++it) {
    TopT& child = *it;
    if (Beyond(child.origin(), TopT::DIM, ball)) {
      CountSubtree(child, counts);
      drop.push_back(child.origin());
    } else if (EvictInNode(child, ball, background, counts)) {
      ++counts.nodes;
      drop.push_back(child.origin());
    }
  }
  for (const openvdb::Coord& origin : drop) root.addTile(RootT::LEVEL, origin, background, false);
  root.eraseBackgroundTiles();  // the root's table entries themselves
  tree.clearAllAccessors();     // cached node pointers may point at freed nodes
  return counts;
}

std::string Format(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

EvictionStats EvictBeyondRadius(Volume& volume, const Eigen::Vector3d& sensor_position,
                                const BoundedMapConfig& config) {
  Require(std::isfinite(config.radius_m) && config.radius_m > 0.0,
          "EvictBeyondRadius: radius_m must be finite and positive [m], got " + Format(config.radius_m));
  Require(sensor_position.allFinite(), "EvictBeyondRadius: sensor_position must be finite, got (" +
                                           Format(sensor_position.x()) + ", " + Format(sensor_position.y()) +
                                           ", " + Format(sensor_position.z()) + ")");
  const double radius_index = config.radius_m / volume.voxel_size_m();
  const Ball ball{volume.WorldToIndex(sensor_position), radius_index * radius_index};

  EvictionStats stats;
  const TreeCounts grid = EvictTree(volume.grid().tree(), ball);
  stats.leaves_evicted = grid.leaves;
  stats.voxels_evicted = grid.voxels;
  stats.nodes_evicted = grid.nodes;
  if (volume.color()) {
    const TreeCounts color = EvictTree(volume.color()->tree(), ball);
    stats.color_leaves_evicted = color.leaves;
    stats.nodes_evicted += color.nodes;
  }
  stats.leaves_kept = volume.LeafCount();
  return stats;
}

}  // namespace voxfuse
