#include <voxfuse/outliers/gmm.hpp>

#include <voxfuse/outliers/kmeans.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>

#include <Eigen/Cholesky>

#include <cmath>
#include <limits>

namespace voxfuse::outliers {
namespace {

constexpr double kLog2Pi = 1.8378770664093453;
constexpr long kBlock = 512;  // rows per parallel block

struct Factor {
  Eigen::MatrixXd lower;  // Cholesky factor of the covariance
  double log_norm = 0;    // log(weight) - 0.5 (d log 2 pi + log det)
};

std::vector<Factor> Factorise(const Gmm& gmm) {
  const long d = gmm.means.front().size();
  std::vector<Factor> factors(gmm.means.size());
  for (size_t k = 0; k < gmm.means.size(); ++k) {
    Eigen::LLT<Eigen::MatrixXd> llt(gmm.covariances[k]);
    Require(llt.info() == Eigen::Success,
            "GMM: covariance of component " + std::to_string(k) + " is not positive definite");
    factors[k].lower = llt.matrixL();
    const double log_det = 2.0 * factors[k].lower.diagonal().array().log().sum();
    factors[k].log_norm =
        std::log(gmm.weights[static_cast<long>(k)]) - 0.5 * (static_cast<double>(d) * kLog2Pi + log_det);
  }
  return factors;
}

// n x k: log(w_k N(x_i | mu_k, C_k)).
Eigen::MatrixXd LogJoint(const Gmm& gmm, const std::vector<Factor>& factors, const Eigen::MatrixXd& x,
                         int num_threads) {
  const long n = x.rows();
  const long k = static_cast<long>(gmm.means.size());
  Eigen::MatrixXd out(n, k);
  const long blocks = (n + kBlock - 1) / kBlock;
#pragma omp parallel for num_threads(ThreadCount(num_threads)) schedule(static)
  for (long b = 0; b < blocks; ++b) {
    const long begin = b * kBlock;
    const long rows = std::min(kBlock, n - begin);
    for (long c = 0; c < k; ++c) {
      Eigen::MatrixXd centred = (x.middleRows(begin, rows).rowwise() - gmm.means[c].transpose()).transpose();
      if (gmm.diagonal) {
        centred.array().colwise() /= factors[c].lower.diagonal().array();
      } else {
        factors[c].lower.triangularView<Eigen::Lower>().solveInPlace(centred);
      }
      out.block(begin, c, rows, 1) =
          (factors[c].log_norm - 0.5 * centred.colwise().squaredNorm().array()).transpose().matrix();
    }
  }
  return out;
}

// Row-wise log-sum-exp of `joint`; `joint` becomes the normalised responsibilities.
Eigen::VectorXd Normalise(Eigen::MatrixXd& joint) {
  Eigen::VectorXd lse(joint.rows());
  for (long i = 0; i < joint.rows(); ++i) {
    const double m = joint.row(i).maxCoeff();
    const double s = (joint.row(i).array() - m).exp().sum();
    lse[i] = m + std::log(s);
    joint.row(i) = (joint.row(i).array() - lse[i]).exp();
  }
  return lse;
}

Eigen::MatrixXd Covariance(const Eigen::MatrixXd& centred, const Eigen::VectorXd& weights, double total,
                           bool diagonal) {
  if (diagonal)  // only the variances: d instead of d^2 sums per row
    return Eigen::MatrixXd((centred.array().square().colwise() * weights.array()).colwise().sum().transpose() / total)
        .asDiagonal();
  return (centred.transpose() * weights.asDiagonal() * centred) / total;
}

}  // namespace

Gmm FitGmm(const Eigen::MatrixXd& x, const GmmConfig& config) {
  const long n = x.rows();
  const long d = x.cols();
  Require(n >= 2 && d >= 1, "GMM: needs at least 2 rows of data");
  Require(config.components >= 1 && config.components <= n,
          "GmmConfig::components must be in [1, " + std::to_string(n) + "], got " + std::to_string(config.components));
  Require(config.regularisation > 0, "GmmConfig::regularisation must be > 0");
  Require(config.max_iterations >= 1, "GmmConfig::max_iterations must be >= 1");
  Require(config.tolerance >= 0, "GmmConfig::tolerance must be >= 0");
  const int k = config.components;
  const Eigen::MatrixXd regulariser = config.regularisation * Eigen::MatrixXd::Identity(d, d);
  const Eigen::RowVectorXd data_mean = x.colwise().mean();
  const Eigen::MatrixXd data_cov =
      Covariance(x.rowwise() - data_mean, Eigen::VectorXd::Ones(n), double(n), config.diagonal);
  auto finish = [&](Eigen::MatrixXd c) {
    if (config.diagonal) c = Eigen::MatrixXd(c.diagonal().asDiagonal());
    return Eigen::MatrixXd(c + regulariser);
  };

  // Initialisation: k-means from k-means++ seeds, then each cluster's weight, mean and covariance.
  KMeansConfig km;
  km.clusters = k;
  km.max_iterations = 20;
  km.restarts = 1;
  km.seed = config.seed;
  km.num_threads = config.num_threads;
  const KMeansModel clusters = FitKMeans(x, km);
  const Eigen::VectorXi label = KMeansAssign(clusters, x, config.num_threads);
  Gmm gmm;
  gmm.diagonal = config.diagonal;
  gmm.weights.resize(k);
  for (int c = 0; c < k; ++c) {
    const Eigen::VectorXd member = (label.array() == c).cast<double>();
    const double count = member.sum();
    gmm.means.push_back(clusters.centres.row(c).transpose());
    gmm.weights[c] = std::max(count, 1.0) / static_cast<double>(n);
    gmm.covariances.push_back(count > static_cast<double>(d) ? finish(Covariance(x.rowwise() - clusters.centres.row(c),
                                                                                 member, count, config.diagonal))
                                                             : finish(data_cov));
  }
  gmm.weights /= gmm.weights.sum();

  double previous = -std::numeric_limits<double>::infinity();
  for (gmm.iterations = 1; gmm.iterations <= config.max_iterations; ++gmm.iterations) {
    Eigen::MatrixXd resp = LogJoint(gmm, Factorise(gmm), x, config.num_threads);
    const double mean_ll = Normalise(resp).mean();
    gmm.mean_log_likelihood = mean_ll;
    if (mean_ll - previous < config.tolerance) break;
    previous = mean_ll;
    const Eigen::VectorXd mass = resp.colwise().sum().transpose();
    for (int c = 0; c < k; ++c) {
      if (mass[c] < 1e-9 * static_cast<double>(n)) {  // starved component: keep its mean, widen it to the data
        gmm.covariances[c] = finish(data_cov);
        gmm.weights[c] = 1.0 / static_cast<double>(n);
        continue;
      }
      gmm.weights[c] = mass[c] / static_cast<double>(n);
      gmm.means[c] = (x.transpose() * resp.col(c)) / mass[c];
      gmm.covariances[c] =
          finish(Covariance(x.rowwise() - gmm.means[c].transpose(), resp.col(c), mass[c], config.diagonal));
    }
    gmm.weights /= gmm.weights.sum();
  }
  gmm.iterations = std::min(gmm.iterations, config.max_iterations);
  return gmm;
}

Eigen::VectorXd GmmLogDensity(const Gmm& gmm, const Eigen::MatrixXd& x, int num_threads) {
  Require(!gmm.means.empty() && gmm.means.size() == gmm.covariances.size() &&
              gmm.weights.size() == static_cast<long>(gmm.means.size()),
          "GMM: empty or inconsistent model");
  Require(gmm.means.front().size() == x.cols(), "GMM: model has dimension " + std::to_string(gmm.means.front().size()) +
                                                    ", data " + std::to_string(x.cols()));
  Eigen::MatrixXd joint = LogJoint(gmm, Factorise(gmm), x, num_threads);
  return Normalise(joint);
}

}  // namespace voxfuse::outliers
