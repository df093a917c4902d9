// k-means finds well-separated clusters; its score is the distance to the nearest centre.
#include <voxfuse/outliers/kmeans.hpp>

#include <voxfuse/core/error.hpp>

#include <gtest/gtest.h>

#include <random>

namespace voxfuse::outliers {
namespace {

const std::vector<Eigen::Vector3d> kCentres = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}};

Eigen::MatrixXd Clusters(long per_cluster, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 0.5);
  Eigen::MatrixXd x(per_cluster * 4, 3);
  for (long i = 0; i < x.rows(); ++i)
    x.row(i) = (kCentres[i % 4] + Eigen::Vector3d(g(rng), g(rng), g(rng))).transpose();
  return x;
}

TEST(KMeans, RecoversSeparatedClusters) {
  const long per = 2000;
  const Eigen::MatrixXd x = Clusters(per, 1);
  KMeansConfig config;
  config.clusters = 4;
  const KMeansModel m = FitKMeans(x, config);
  for (const auto& c : kCentres) {
    double best = 1e9;
    for (long k = 0; k < 4; ++k) best = std::min(best, (m.centres.row(k).transpose() - c).norm());
    // Standard error of a centre: 0.5 * sqrt(3 / 2000) = 0.019 (3 axes); 0.1 is 5 of them.
    EXPECT_LT(best, 0.1);
  }
  // Inertia ~ n * 3 * 0.5^2 = 6000 for the true partition.
  EXPECT_NEAR(m.inertia / (4.0 * per * 3 * 0.25), 1.0, 0.05);
}

TEST(KMeans, ScoreIsTheDistanceToTheNearestCentreAndRunsAreDeterministic) {
  const Eigen::MatrixXd x = Clusters(500, 2);
  KMeansConfig config;
  config.clusters = 6;  // more than the true 4: still a valid partition
  const KMeansModel a = FitKMeans(x, config);
  config.num_threads = 1;
  const KMeansModel b = FitKMeans(x, config);
  EXPECT_EQ(a.centres, b.centres);
  const Eigen::MatrixXd probe = Eigen::MatrixXd::Random(50, 3) * 12;
  const Eigen::VectorXd score = KMeansScore(a, probe);
  for (long i = 0; i < probe.rows(); ++i) {
    double best = 1e300;
    for (long k = 0; k < a.centres.rows(); ++k) best = std::min(best, (probe.row(i) - a.centres.row(k)).norm());
    EXPECT_DOUBLE_EQ(score[i], best);
  }
  const Eigen::MatrixXd seeds = KMeansPlusPlusSeeds(x, 4, 9);
  for (long i = 0; i < 4; ++i)
    for (long j = i + 1; j < 4; ++j) EXPECT_GT((seeds.row(i) - seeds.row(j)).norm(), 0);
}

TEST(KMeans, RejectsBadConfigs) {
  const Eigen::MatrixXd x = Eigen::MatrixXd::Random(5, 2);
  KMeansConfig config;
  config.clusters = 6;
  EXPECT_THROW(FitKMeans(x, config), Error);
  config.clusters = 0;
  EXPECT_THROW(FitKMeans(x, config), Error);
  config.clusters = 5;  // one centre per row
  EXPECT_NEAR(FitKMeans(x, config).inertia, 0, 1e-20);
}

}  // namespace
}  // namespace voxfuse::outliers
