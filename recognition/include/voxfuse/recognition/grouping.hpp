// Geometric-consistency grouping of model-scene correspondences (Chen & Bhanu 2007, as in PCL's
// GeometricConsistencyGrouping): a rigid motion preserves distances, so correspondences of one instance
// agree pairwise on |m_i - m_j| = |s_i - s_j|.
#pragma once

#include <voxfuse/recognition/matching.hpp>

#include <Eigen/Core>

#include <vector>

namespace voxfuse::recognition {

struct GroupingConfig {
  /// A correspondence joins a group when, for every member, the model and scene pairwise distances differ
  /// by less than this [m]. About twice the keypoint/scene resolution.
  double consensus_epsilon_m = 0.01;
  size_t min_group_size = 5;  ///< groups smaller than this are dropped
  /// Pairs closer than this in the model [m] give no distance constraint worth having; the member is still
  /// checked against the others. 0 = check every pair (PCL's behaviour).
  double min_pair_distance_m = 0.0;
};

/// Indices into the correspondence list passed to GroupGeometricConsistency, seed first.
struct CorrespondenceGroup {
  std::vector<size_t> members;
};

/// Greedy grouping: correspondences are visited by increasing descriptor distance; each one not yet in a
/// group seeds a new group, which then takes every other free correspondence (same order) consistent with
/// all its members and not reusing a model or scene keypoint already in it. A group of at least
/// min_group_size is kept and its members become used. Serial and deterministic; O(n^2 * group size).
/// @throw voxfuse::Error when a correspondence indexes beyond the point lists or epsilon is not positive.
std::vector<CorrespondenceGroup> GroupGeometricConsistency(const std::vector<Eigen::Vector3d>& model_points,
                                                           const std::vector<Eigen::Vector3d>& scene_points,
                                                           const std::vector<Correspondence>& correspondences,
                                                           const GroupingConfig& config = {});

}  // namespace voxfuse::recognition
