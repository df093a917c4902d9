// KdTree radius, k-nearest and nearest queries against brute force; non-finite points and empty trees.
#include "voxfuse/core/error.hpp"
#include "voxfuse/core/kdtree.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace voxfuse {
namespace {

std::vector<Eigen::Vector3d> RandomPoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(u(rng), u(rng), 0.3 * u(rng));
  // Duplicates and a grid-aligned cluster exercise ties and equal split coordinates.
  for (int i = 0; i < 50; ++i) pts.push_back(pts[i * 7]);
  for (int i = 0; i < 64; ++i) pts.emplace_back(0.1 * (i % 4), 0.1 * ((i / 4) % 4), 0.1 * (i / 16));
  return pts;
}

TEST(KdTree, RadiusAndKnnMatchBruteForceExactly) {
  const auto pts = RandomPoints(5000, 1);
  const KdTree tree(pts, 8);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1.1, 1.1);
  for (int q = 0; q < 200; ++q) {
    const Eigen::Vector3d c(u(rng), u(rng), 0.3 * u(rng));
    const double r = 0.02 + 0.2 * (q % 5);
    std::vector<int> expect;
    std::vector<std::pair<double, int>> by_dist;
    for (int i = 0; i < static_cast<int>(pts.size()); ++i) {
      const double d2 = (pts[i] - c).squaredNorm();
      if (d2 <= r * r) expect.push_back(i);
      by_dist.emplace_back(d2, i);
    }
    std::vector<int> got;
    std::vector<double> sq;
    tree.RadiusSearch(c, r, got, sq);
    ASSERT_EQ(got, expect) << "query " << q;
    for (size_t i = 0; i < got.size(); ++i) EXPECT_DOUBLE_EQ(sq[i], (pts[got[i]] - c).squaredNorm());

    std::sort(by_dist.begin(), by_dist.end());
    const int k = 1 + q % 17;
    const auto knn = tree.Knn(c, k);
    ASSERT_EQ(static_cast<int>(knn.size()), k);
    for (int i = 0; i < k; ++i) EXPECT_EQ(knn[i], by_dist[i].second) << "query " << q << " rank " << i;
    double d2 = 0;
    EXPECT_EQ(tree.Nearest(c, &d2), by_dist[0].second);
    EXPECT_DOUBLE_EQ(d2, by_dist[0].first);
  }
}

TEST(KdTree, SkipsNonFinitePointsAndHandlesEmpty) {
  std::vector<Eigen::Vector3d> pts = {{0, 0, 0}, {NAN, 0, 0}, {1, 0, 0}};
  const KdTree tree(pts);
  EXPECT_EQ(tree.size(), 2u);
  EXPECT_EQ(tree.RadiusSearch({0.5, 0, 0}, 10.0), (std::vector<int>{0, 2}));
  EXPECT_EQ(tree.Knn({0.9, 0, 0}, 5), (std::vector<int>{2, 0}));
  const KdTree empty(std::vector<Eigen::Vector3d>{});
  EXPECT_EQ(empty.Nearest({0, 0, 0}), -1);
  EXPECT_TRUE(empty.RadiusSearch({0, 0, 0}, 1.0).empty());
  EXPECT_THROW(KdTree(pts, 0), Error);
}

}  // namespace
}  // namespace voxfuse
