#include <voxfuse/outliers/mahalanobis.hpp>

#include <voxfuse/core/error.hpp>

#include <Eigen/Cholesky>

namespace voxfuse::outliers {

MahalanobisModel FitMahalanobis(const Eigen::MatrixXd& x, const MahalanobisConfig& config) {
  const long n = x.rows();
  const long d = x.cols();
  Require(n >= 2 && d >= 1, "Mahalanobis: needs at least 2 rows of data");
  Require(config.shrinkage <= 1, "MahalanobisConfig::shrinkage must be <= 1 (negative = Ledoit-Wolf)");
  MahalanobisModel m;
  m.mean = x.colwise().mean().transpose();
  const Eigen::MatrixXd centred = x.rowwise() - m.mean.transpose();
  const Eigen::MatrixXd s = centred.transpose() * centred / static_cast<double>(n);
  const double mu = s.trace() / static_cast<double>(d);
  const Eigen::MatrixXd target = mu * Eigen::MatrixXd::Identity(d, d);
  double lambda = config.shrinkage;
  if (lambda < 0) {
    // Ledoit & Wolf (2004), lemma 3.3: lambda = min(1, b^2 / d^2) with d^2 = ||S - mu I||^2 and
    // b^2 = 1/n^2 sum_i ||x_i x_i^T - S||^2 (Frobenius norms; constant factors cancel).
    const double d2 = (s - target).squaredNorm();
    // sum_i ||x_i x_i^T - S||^2 = sum_i ||x_i||^4 - n ||S||^2, since sum_i x_i x_i^T = n S: O(n d), not O(n d^2).
    const double b2_sum =
        centred.rowwise().squaredNorm().array().square().sum() - static_cast<double>(n) * s.squaredNorm();
    double b2 = std::max(0.0, b2_sum);
    b2 /= static_cast<double>(n) * static_cast<double>(n);
    lambda = d2 > 0 ? std::min(1.0, b2 / d2) : 1.0;
  }
  m.shrinkage = lambda;
  m.covariance = (1 - lambda) * s + lambda * target;
  if (mu <= 0) m.covariance += 1e-12 * Eigen::MatrixXd::Identity(d, d);  // constant data: keep it invertible
  return m;
}

Eigen::VectorXd MahalanobisScore(const MahalanobisModel& model, const Eigen::MatrixXd& x) {
  Require(model.mean.size() == x.cols(), "Mahalanobis: model has dimension " + std::to_string(model.mean.size()) +
                                             ", data " + std::to_string(x.cols()));
  Eigen::LLT<Eigen::MatrixXd> llt(model.covariance);
  Require(llt.info() == Eigen::Success, "Mahalanobis: covariance is not positive definite");
  Eigen::MatrixXd centred = (x.rowwise() - model.mean.transpose()).transpose();
  llt.matrixL().solveInPlace(centred);
  return centred.colwise().squaredNorm().transpose();
}

}  // namespace voxfuse::outliers
