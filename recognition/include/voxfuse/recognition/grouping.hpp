// Geometric-consistency grouping of model-scene correspondences (Chen & Bhanu 2007, as in PCL's
// GeometricConsistencyGrouping): a rigid motion preserves distances, so correspondences of one instance
// agree pairwise on |m_i - m_j| = |s_i - s_j|.
#pragma once

#include <voxfuse/recognition/matching.hpp>

#include <Eigen/Core>

#include <vector>

namespace voxfuse::recognition {

/// How groups are formed from the consistent pairs.
enum class GroupingStrategy {
  /// PCL's GeometricConsistencyGrouping: each free correspondence (by increasing descriptor distance) seeds a
  /// group that takes, in the same order, every free correspondence consistent with all members; the members of
  /// a kept group are used up. Fast, but a true match taken by an earlier wrong group is lost to its own.
  kGreedy,
  /// Every correspondence seeds a group from the correspondences consistent with it (used or not), taken by how
  /// many of the others they are consistent with, most first; identical groups are kept once. A set of mutually
  /// consistent true matches then forms one group from any of its seeds, however the wrong ones interleave.
  kConsensus,
};

struct GroupingConfig {
  /// A correspondence joins a group when, for every member, the model and scene pairwise distances differ
  /// by less than this [m]. About twice the keypoint/scene resolution.
  double consensus_epsilon_m = 0.01;
  size_t min_group_size = 5;  ///< groups smaller than this are dropped
  /// Pairs closer than this in the model [m] give no distance constraint worth having; the member is still
  /// checked against the others. 0 = check every pair (PCL's behaviour).
  double min_pair_distance_m = 0.0;
  GroupingStrategy strategy = GroupingStrategy::kConsensus;
  /// kConsensus keeps the pairwise consistency of its matches as an n x n bit matrix: at most this many matches
  /// (smallest descriptor distances) take part, 20000 = 50 MB; 0 = all.
  size_t max_consensus_matches = 20000;
  int num_threads = 0;  ///< kConsensus: 0 = OpenMP default (groups are the same for any thread count)
};

/// Indices into the correspondence list passed to GroupGeometricConsistency, seed first.
struct CorrespondenceGroup {
  std::vector<size_t> members;
};

/// Groups of correspondences consistent with one another and not reusing a model or scene keypoint, at least
/// min_group_size each, by config.strategy. kGreedy: serial, O(n^2 * group size). kConsensus: n^2 pair checks
/// into a bit matrix, then per seed O(k * n / 64) for its k consistent matches, parallel over seeds; groups
/// largest first (ties: by the seed's descriptor distance).
/// Deterministic for any thread count.
/// @throw voxfuse::Error when a correspondence indexes beyond the point lists or epsilon is not positive.
std::vector<CorrespondenceGroup> GroupGeometricConsistency(const std::vector<Eigen::Vector3d>& model_points,
                                                           const std::vector<Eigen::Vector3d>& scene_points,
                                                           const std::vector<Correspondence>& correspondences,
                                                           const GroupingConfig& config = {});

}  // namespace voxfuse::recognition
