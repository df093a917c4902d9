// Mahalanobis scores follow a chi-square law on Gaussian data; Ledoit-Wolf shrinkage behaves as documented.
#include <voxfuse/outliers/mahalanobis.hpp>

#include <voxfuse/core/error.hpp>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace voxfuse::outliers {
namespace {

// Regularised lower incomplete gamma P(a, x) by its power series (converges for every x > 0).
double GammaP(double a, double x) {
  if (x <= 0) return 0;
  double term = 1.0 / a, sum = term;
  for (int n = 1; n < 1000 && term > sum * 1e-16; ++n) {
    term *= x / (a + n);
    sum += term;
  }
  return std::exp(a * std::log(x) - x - std::lgamma(a)) * sum;
}

double ChiSquareCdf(double x, int dof) { return GammaP(0.5 * dof, 0.5 * x); }

Eigen::MatrixXd Gaussian(long n, const Eigen::VectorXd& mean, const Eigen::MatrixXd& cov, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::MatrixXd l = cov.llt().matrixL();
  Eigen::MatrixXd x(n, mean.size());
  for (long i = 0; i < n; ++i) {
    Eigen::VectorXd z(mean.size());
    for (long j = 0; j < z.size(); ++j) z[j] = g(rng);
    x.row(i) = (mean + l * z).transpose();
  }
  return x;
}

TEST(Mahalanobis, ScoresFollowChiSquare) {
  const int d = 5;
  Eigen::MatrixXd a = Eigen::MatrixXd::Random(d, d);
  const Eigen::MatrixXd cov = a * a.transpose() + 0.5 * Eigen::MatrixXd::Identity(d, d);
  const Eigen::VectorXd mean = Eigen::VectorXd::LinSpaced(d, -3, 3);
  const long n = 20000;
  MahalanobisConfig config;
  config.shrinkage = 0;  // the maximum-likelihood covariance: scores are chi-square(d) up to estimation error
  const MahalanobisModel model = FitMahalanobis(Gaussian(n, mean, cov, 1), config);
  const Eigen::VectorXd scores = MahalanobisScore(model, Gaussian(n, mean, cov, 2));
  std::vector<double> sorted(scores.data(), scores.data() + n);
  std::sort(sorted.begin(), sorted.end());
  double ks = 0;
  for (long i = 0; i < n; ++i) {
    const double f = ChiSquareCdf(sorted[i], d);
    ks = std::max({ks, std::abs(f - double(i) / n), std::abs(f - double(i + 1) / n)});
  }
  // Kolmogorov-Smirnov at the 1 % level: 1.63 / sqrt(n) = 0.0115; the fitted mean and covariance (20000 rows,
  // 20 parameters) move the law by O(d / n), far below that.
  EXPECT_LT(ks, 1.63 / std::sqrt(double(n)));
  EXPECT_NEAR(scores.mean(), d, 4 * std::sqrt(2.0 * d / n) + 0.01);  // chi-square mean d, variance 2d
}

TEST(Mahalanobis, LedoitWolfShrinksLittleWithManyRowsAndMuchWithFew) {
  const int d = 10;
  Eigen::MatrixXd cov = Eigen::MatrixXd::Identity(d, d);
  cov.diagonal() = Eigen::VectorXd::LinSpaced(d, 0.5, 5);
  const MahalanobisModel many = FitMahalanobis(Gaussian(50000, Eigen::VectorXd::Zero(d), cov, 3));
  EXPECT_LT(many.shrinkage, 0.01);
  const MahalanobisModel few = FitMahalanobis(Gaussian(8, Eigen::VectorXd::Zero(d), cov, 4));
  EXPECT_GT(few.shrinkage, 0.1);  // 8 rows in 10 dimensions: S is singular, shrinkage makes it invertible
  EXPECT_TRUE(MahalanobisScore(few, Eigen::MatrixXd::Zero(1, d)).allFinite());
  // A covariance that is already a multiple of the identity is the shrinkage target: lambda near 1.
  const MahalanobisModel iso =
      FitMahalanobis(Gaussian(200, Eigen::VectorXd::Zero(d), Eigen::MatrixXd::Identity(d, d), 5));
  EXPECT_GT(iso.shrinkage, 0.5);
}

TEST(Mahalanobis, FixedShrinkageAndErrors) {
  const Eigen::MatrixXd x = Gaussian(100, Eigen::VectorXd::Zero(3), Eigen::MatrixXd::Identity(3, 3), 6);
  MahalanobisConfig config;
  config.shrinkage = 1;
  const MahalanobisModel m = FitMahalanobis(x, config);
  EXPECT_DOUBLE_EQ(m.shrinkage, 1.0);
  EXPECT_NEAR((m.covariance - m.covariance(0, 0) * Eigen::MatrixXd::Identity(3, 3)).norm(), 0, 1e-12);
  config.shrinkage = 1.5;
  EXPECT_THROW(FitMahalanobis(x, config), Error);
  EXPECT_THROW(FitMahalanobis(x.topRows(1)), Error);
  EXPECT_THROW(MahalanobisScore(m, Eigen::MatrixXd::Zero(1, 4)), Error);
}

}  // namespace
}  // namespace voxfuse::outliers
