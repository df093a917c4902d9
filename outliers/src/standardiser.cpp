#include <voxfuse/outliers/standardiser.hpp>

#include <voxfuse/core/error.hpp>

namespace voxfuse::outliers {

Standardiser FitStandardiser(const Eigen::MatrixXd& x, double min_scale) {
  Require(x.rows() >= 2, "standardiser: needs at least 2 rows, got " + std::to_string(x.rows()));
  Require(min_scale > 0, "standardiser: min_scale must be > 0");
  Standardiser s;
  s.mean = x.colwise().mean().transpose();
  const Eigen::MatrixXd centred = x.rowwise() - s.mean.transpose();
  s.scale = (centred.colwise().squaredNorm() / static_cast<double>(x.rows() - 1)).cwiseSqrt().transpose();
  s.scale = s.scale.cwiseMax(min_scale);
  return s;
}

Eigen::MatrixXd Standardise(const Standardiser& s, const Eigen::MatrixXd& x) {
  Require(x.cols() == s.mean.size(),
          "standardiser: fitted on " + std::to_string(s.mean.size()) + " features, given " + std::to_string(x.cols()));
  return (x.rowwise() - s.mean.transpose()).array().rowwise() / s.scale.transpose().array();
}

}  // namespace voxfuse::outliers
