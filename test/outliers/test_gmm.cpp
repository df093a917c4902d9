// The GMM recovers the parameters of a sampled 3-component mixture.
#include <voxfuse/outliers/gmm.hpp>

#include <voxfuse/core/error.hpp>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace voxfuse::outliers {
namespace {

struct Truth {
  std::vector<double> weights = {0.5, 0.3, 0.2};
  std::vector<Eigen::Vector2d> means = {{0, 0}, {6, 1}, {-2, 7}};
  std::vector<Eigen::Matrix2d> covariances;
  Truth() {
    Eigen::Matrix2d a, b, c;
    a << 1.0, 0.6, 0.6, 1.5;
    b << 0.5, -0.2, -0.2, 0.4;
    c << 2.0, 0.0, 0.0, 0.3;
    covariances = {a, b, c};
  }
};

Eigen::MatrixXd Sample(const Truth& truth, long n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::discrete_distribution<int> pick(truth.weights.begin(), truth.weights.end());
  Eigen::MatrixXd x(n, 2);
  for (long i = 0; i < n; ++i) {
    const int k = pick(rng);
    const Eigen::Matrix2d l = truth.covariances[k].llt().matrixL();
    x.row(i) = (truth.means[k] + l * Eigen::Vector2d(g(rng), g(rng))).transpose();
  }
  return x;
}

TEST(Gmm, RecoversThreeComponentMixture) {
  const Truth truth;
  const long n = 9000;
  const Eigen::MatrixXd x = Sample(truth, n, 11);
  GmmConfig config;
  config.diagonal = false;
  config.regularisation = 1e-6;
  const Gmm gmm = FitGmm(x, config);
  ASSERT_EQ(gmm.means.size(), 3u);
  EXPECT_NEAR(gmm.weights.sum(), 1.0, 1e-12);
  for (int k = 0; k < 3; ++k) {
    int best = 0;
    for (int j = 1; j < 3; ++j)
      if ((gmm.means[j] - truth.means[k]).norm() < (gmm.means[best] - truth.means[k]).norm()) best = j;
    const double n_k = truth.weights[k] * n;
    // Standard errors: weight sqrt(w(1-w)/n) <= 0.0053; mean sigma/sqrt(n_k) <= 1.4/sqrt(1800) = 0.033;
    // covariance entry ~ sigma^2 sqrt(2/n_k) <= 2 * 0.033 = 0.067. Tolerances are about 4-5 standard errors.
    EXPECT_NEAR(gmm.weights[best], truth.weights[k], 0.025) << "component " << k;
    EXPECT_LT((gmm.means[best] - truth.means[k]).norm(), 0.15) << "component " << k;
    const double cov_error = (gmm.covariances[best] - truth.covariances[k]).cwiseAbs().maxCoeff();
    EXPECT_LT(cov_error, 5 * truth.covariances[k].maxCoeff() * std::sqrt(2.0 / n_k)) << "component " << k;
  }
}

TEST(Gmm, LogDensityMatchesTheFormulaAndIsDeterministic) {
  const Truth truth;
  const Eigen::MatrixXd x = Sample(truth, 3000, 5);
  GmmConfig config;
  config.diagonal = false;
  const Gmm a = FitGmm(x, config);
  const Gmm b = FitGmm(x, config);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a.means[k], b.means[k]);
  EXPECT_EQ(GmmLogDensity(a, x, 1), GmmLogDensity(a, x, 2));
  // Direct evaluation of log sum_k w_k N(x | mu_k, C_k) for a few rows.
  const Eigen::VectorXd log_density = GmmLogDensity(a, x);
  for (long i = 0; i < 20; ++i) {
    double p = 0;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2d d = x.row(i).transpose() - a.means[k];
      const Eigen::Matrix2d c = a.covariances[k];
      p += a.weights[k] * std::exp(-0.5 * d.dot(c.inverse() * d)) / (2 * M_PI * std::sqrt(c.determinant()));
    }
    EXPECT_NEAR(log_density[i], std::log(p), 1e-9);
  }
  // The mean log-likelihood is that of the model it reports.
  EXPECT_NEAR(a.mean_log_likelihood, log_density.mean(), 1e-3);
}

TEST(Gmm, DiagonalCovariancesStayDiagonal) {
  Truth truth;
  for (auto& c : truth.covariances) c = Eigen::Matrix2d(c.diagonal().asDiagonal());
  const long n = 9000;
  const Eigen::MatrixXd x = Sample(truth, n, 3);
  GmmConfig config;  // diagonal by default
  config.regularisation = 1e-6;
  const Gmm gmm = FitGmm(x, config);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(gmm.covariances[k](0, 1), 0.0);
    int best = 0;
    for (int j = 1; j < 3; ++j)
      if ((gmm.means[j] - truth.means[k]).norm() < (gmm.means[best] - truth.means[k]).norm()) best = j;
    EXPECT_LT((gmm.means[best] - truth.means[k]).norm(), 0.15);
    EXPECT_LT((gmm.covariances[best] - truth.covariances[k]).cwiseAbs().maxCoeff(),
              5 * truth.covariances[k].maxCoeff() * std::sqrt(2.0 / (truth.weights[k] * n)));
  }
}

TEST(Gmm, RejectsBadConfigs) {
  const Eigen::MatrixXd x = Eigen::MatrixXd::Random(10, 2);
  GmmConfig config;
  config.components = 11;
  EXPECT_THROW(FitGmm(x, config), Error);
  config.components = 2;
  config.regularisation = 0;
  EXPECT_THROW(FitGmm(x, config), Error);
  // Duplicated rows: the regulariser keeps every covariance invertible.
  GmmConfig ok;
  const Gmm g = FitGmm(Eigen::MatrixXd::Ones(50, 3), ok);
  EXPECT_TRUE(GmmLogDensity(g, Eigen::MatrixXd::Ones(2, 3)).allFinite());
}

}  // namespace
}  // namespace voxfuse::outliers
