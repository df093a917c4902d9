// KdTree's distance-bounded Nearest / Knn (the ICP correspondence and normal queries) against brute force.
#include "voxfuse/core/kdtree.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

namespace voxfuse {
namespace {

/// (squared distance, index) of every finite point within max_distance_m, sorted by distance then index.
std::vector<std::pair<double, int>> BruteForce(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& q,
                                               double max_distance_m) {
  std::vector<std::pair<double, int>> all;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (!pts[i].allFinite()) continue;
    const double d2 = (pts[i] - q).squaredNorm();
    if (d2 <= max_distance_m * max_distance_m) all.push_back({d2, static_cast<int>(i)});
  }
  std::sort(all.begin(), all.end());
  return all;
}

void ExpectBoundedQueriesMatch(const KdTree& tree, const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& q,
                               int k, double max_distance_m) {
  const auto truth = BruteForce(pts, q, max_distance_m);
  double d2 = -1.0;
  const int nn = tree.Nearest(q, max_distance_m, &d2);
  if (truth.empty()) {
    EXPECT_EQ(nn, -1);
    EXPECT_EQ(d2, std::numeric_limits<double>::infinity());
  } else {
    EXPECT_EQ(nn, truth[0].second);
    EXPECT_EQ(d2, truth[0].first);  // same arithmetic as the brute force: exact
  }
  std::vector<int> idx;
  std::vector<double> sq;
  tree.Knn(q, k, max_distance_m, idx, sq);
  const size_t expected = std::min(truth.size(), static_cast<size_t>(k));
  ASSERT_EQ(idx.size(), expected);
  ASSERT_EQ(sq.size(), expected);
  for (size_t j = 0; j < expected; ++j) {
    EXPECT_EQ(idx[j], truth[j].second);
    EXPECT_EQ(sq[j], truth[j].first);
  }
}

TEST(KdTreeBounded, NearestAndKnnMatchBruteForceForAllBounds) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> pts(3000);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  pts[17] = Eigen::Vector3d(std::nan(""), 0.0, 0.0);  // left out of the tree, never returned
  const KdTree tree(pts, 8);
  const double bounds[] = {0.02, 0.05, 0.1, 0.3, 10.0, std::numeric_limits<double>::infinity()};
  for (int q = 0; q < 200; ++q) {
    const Eigen::Vector3d query(u(rng), u(rng), u(rng));
    for (double b : bounds) ExpectBoundedQueriesMatch(tree, pts, query, 8, b);
    // Just below the nearest distance finds nothing (inclusiveness at exact distances: the lattice test).
    const auto all = BruteForce(pts, query, 10.0);
    EXPECT_EQ(tree.Nearest(query, 0.999 * std::sqrt(all[0].first), nullptr), -1);
    // Unbounded overloads agree with the bounded ones at an infinite bound.
    EXPECT_EQ(tree.Nearest(query), tree.Nearest(query, std::numeric_limits<double>::infinity(), nullptr));
  }
}

TEST(KdTreeBounded, TiesResolveToTheSmallerIndex) {
  // Integer lattice with duplicates: many exactly equidistant points, and bounds that equal distances exactly
  // (squared distances are multiples of 0.25, exact in double), so the inclusive bound is tested too.
  std::vector<Eigen::Vector3d> pts;
  for (int rep = 0; rep < 2; ++rep)
    for (int x = 0; x < 8; ++x)
      for (int y = 0; y < 8; ++y)
        for (int z = 0; z < 8; ++z) pts.push_back(Eigen::Vector3d(x, y, z));
  std::reverse(pts.begin(), pts.end());  // so the tree order differs from the index order
  const KdTree tree(pts, 3);
  std::mt19937 rng(9);
  std::uniform_int_distribution<int> c(0, 14);
  for (int q = 0; q < 300; ++q) {
    const Eigen::Vector3d query(0.5 * c(rng), 0.5 * c(rng), 0.5 * c(rng));  // on lattice, faces or centres
    for (double b : {0.0, 0.5, 0.75, 1.0, 1.5, 3.0}) ExpectBoundedQueriesMatch(tree, pts, query, 7, b);
  }
}

TEST(KdTreeBounded, WarmStartedNearestHasTheSameAnswer) {
  // Any near_index (a close point, a far one, the left-out NaN point, out of range, none) bounds the search
  // without changing its answer, ties included (lattice with duplicates).
  std::vector<Eigen::Vector3d> pts;
  for (int rep = 0; rep < 2; ++rep)
    for (int x = 0; x < 6; ++x)
      for (int y = 0; y < 6; ++y)
        for (int z = 0; z < 6; ++z) pts.push_back(Eigen::Vector3d(x, y, z));
  pts[5] = Eigen::Vector3d(std::nan(""), 0.0, 0.0);
  const KdTree tree(pts, 3);
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> c(0, 10);
  std::uniform_int_distribution<int> any(-1, static_cast<int>(pts.size()) + 3);
  for (int q = 0; q < 300; ++q) {
    const Eigen::Vector3d query(0.5 * c(rng), 0.5 * c(rng), 0.5 * c(rng));
    for (double b : {0.5, 1.0, 3.0, std::numeric_limits<double>::infinity()}) {
      double d2_ref = 0.0, d2 = 0.0;
      const int ref = tree.Nearest(query, b, &d2_ref);
      for (int hint : {ref, 5, any(rng), any(rng)}) {
        EXPECT_EQ(tree.Nearest(query, b, hint, &d2), ref);
        EXPECT_EQ(d2, d2_ref);
      }
    }
  }
}

TEST(KdTreeBounded, EmptyTreeAndInvalidBoundsFindNothing) {
  const KdTree empty(std::vector<Eigen::Vector3d>{});
  double d2 = 0.0;
  EXPECT_EQ(empty.Nearest({0, 0, 0}, 1.0, &d2), -1);
  EXPECT_EQ(d2, std::numeric_limits<double>::infinity());
  std::vector<int> idx{1};
  std::vector<double> sq{1.0};
  empty.Knn({0, 0, 0}, 3, 1.0, idx, sq);
  EXPECT_TRUE(idx.empty() && sq.empty());

  const KdTree tree(std::vector<Eigen::Vector3d>{{0, 0, 0}, {1, 0, 0}});
  EXPECT_EQ(tree.Nearest({0, 0, 0}, -1.0, nullptr), -1);
  EXPECT_EQ(tree.Nearest({0, 0, 0}, std::nan(""), nullptr), -1);
  EXPECT_EQ(tree.Nearest({std::nan(""), 0, 0}, 1.0, nullptr), -1);
  tree.Knn({0, 0, 0}, 2, -1.0, idx, sq);
  EXPECT_TRUE(idx.empty());
  tree.Knn({0, 0, 0}, 0, 1.0, idx, sq);
  EXPECT_TRUE(idx.empty());
  tree.Knn({0, 0, 0}, 5, 1.0, idx, sq);  // k larger than the tree: all within the bound
  EXPECT_EQ(idx, (std::vector<int>{0, 1}));
}

}  // namespace
}  // namespace voxfuse
