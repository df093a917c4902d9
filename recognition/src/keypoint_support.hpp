// Private helpers shared by the keypoint detectors (not installed).
#pragma once

#include "voxfuse/core/kdtree.hpp"
#include <voxfuse/core/parallel.hpp>

#include <Eigen/Core>
#include <omp.h>

#include <vector>

namespace voxfuse::recognition::detail {

inline int Threads(int requested) { return ThreadCount(requested); }

/// Indices i with candidate[i] whose response is the strict maximum among the candidates within radius_m
/// (equal responses: the lowest index wins). radius_m <= 0 returns all candidates. Ascending, deterministic.
std::vector<int> NonMaxSuppression(const std::vector<Eigen::Vector3d>& points, const KdTree& tree,
                                   const std::vector<double>& response, const std::vector<char>& candidate,
                                   double radius_m, int num_threads);

}  // namespace voxfuse::recognition::detail
