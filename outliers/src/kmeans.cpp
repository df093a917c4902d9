#include <voxfuse/outliers/kmeans.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>

#include "random.hpp"

#include <limits>

namespace voxfuse::outliers {
namespace {

// Nearest centre and its squared distance for every row.
void Assign(const Eigen::MatrixXd& x, const Eigen::MatrixXd& centres, Eigen::VectorXi& label, Eigen::VectorXd& dist2,
            int num_threads) {
  const long n = x.rows();
  label.resize(n);
  dist2.resize(n);
#pragma omp parallel for num_threads(ThreadCount(num_threads)) schedule(static)
  for (long i = 0; i < n; ++i) {
    double best = std::numeric_limits<double>::infinity();
    int best_k = 0;
    for (int k = 0; k < centres.rows(); ++k) {
      const double d = (x.row(i) - centres.row(k)).squaredNorm();
      if (d < best) {
        best = d;
        best_k = k;
      }
    }
    label[i] = best_k;
    dist2[i] = best;
  }
}

}  // namespace

Eigen::MatrixXd KMeansPlusPlusSeeds(const Eigen::MatrixXd& x, int k, std::uint64_t seed) {
  const long n = x.rows();
  Require(k >= 1 && k <= n, "k-means++: k must be in [1, " + std::to_string(n) + "], got " + std::to_string(k));
  detail::Random random(seed);
  Eigen::MatrixXd centres(k, x.cols());
  centres.row(0) = x.row(random.Integer(0, n - 1));
  Eigen::VectorXd d2 = (x.rowwise() - centres.row(0)).rowwise().squaredNorm();
  for (int c = 1; c < k; ++c) {
    const double total = d2.sum();
    long pick = 0;
    if (total > 0) {
      double target = random.Uniform() * total;
      for (pick = 0; pick < n - 1; ++pick) {
        target -= d2[pick];
        if (target < 0 && d2[pick] > 0) break;
      }
    } else {
      pick = random.Integer(0, n - 1);  // every row coincides with a centre already
    }
    centres.row(c) = x.row(pick);
    d2 = d2.cwiseMin((x.rowwise() - centres.row(c)).rowwise().squaredNorm());
  }
  return centres;
}

KMeansModel FitKMeans(const Eigen::MatrixXd& x, const KMeansConfig& config) {
  Require(x.rows() >= 1 && x.cols() >= 1, "k-means: no data");
  Require(config.clusters >= 1 && config.clusters <= x.rows(), "KMeansConfig::clusters must be in [1, " +
                                                                   std::to_string(x.rows()) + "], got " +
                                                                   std::to_string(config.clusters));
  Require(config.max_iterations >= 1, "KMeansConfig::max_iterations must be >= 1");
  Require(config.restarts >= 1, "KMeansConfig::restarts must be >= 1");
  const int k = config.clusters;
  KMeansModel best;
  best.inertia = std::numeric_limits<double>::infinity();
  for (int r = 0; r < config.restarts; ++r) {
    KMeansModel m;
    m.centres = KMeansPlusPlusSeeds(x, k, config.seed + 0x9E3779B97F4A7C15ull * static_cast<std::uint64_t>(r));
    Eigen::VectorXi label, previous;
    Eigen::VectorXd dist2;
    for (m.iterations = 1; m.iterations <= config.max_iterations; ++m.iterations) {
      Assign(x, m.centres, label, dist2, config.num_threads);
      if (previous.size() == label.size() && previous == label) break;
      previous = label;
      Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(k, x.cols());
      Eigen::VectorXd counts = Eigen::VectorXd::Zero(k);
      for (long i = 0; i < x.rows(); ++i) {
        sums.row(label[i]) += x.row(i);
        counts[label[i]] += 1;
      }
      for (int c = 0; c < k; ++c) {
        if (counts[c] > 0) {
          m.centres.row(c) = sums.row(c) / counts[c];
        } else {
          long far = 0;
          dist2.maxCoeff(&far);
          m.centres.row(c) = x.row(far);
          dist2[far] = 0;
        }
      }
    }
    m.iterations = std::min(m.iterations, config.max_iterations);
    Assign(x, m.centres, label, dist2, config.num_threads);
    m.inertia = dist2.sum();
    if (m.inertia < best.inertia) best = m;
  }
  return best;
}

Eigen::VectorXi KMeansAssign(const KMeansModel& model, const Eigen::MatrixXd& x, int num_threads) {
  Require(model.centres.rows() >= 1 && model.centres.cols() == x.cols(), "k-means: model and data dimensions differ");
  Eigen::VectorXi label;
  Eigen::VectorXd dist2;
  Assign(x, model.centres, label, dist2, num_threads);
  return label;
}

Eigen::VectorXd KMeansScore(const KMeansModel& model, const Eigen::MatrixXd& x, int num_threads) {
  Require(model.centres.rows() >= 1 && model.centres.cols() == x.cols(), "k-means: model and data dimensions differ");
  Eigen::VectorXi label;
  Eigen::VectorXd dist2;
  Assign(x, model.centres, label, dist2, num_threads);
  return dist2.cwiseSqrt();
}

}  // namespace voxfuse::outliers
