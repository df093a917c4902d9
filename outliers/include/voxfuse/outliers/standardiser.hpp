// Per-feature affine standardisation fitted on training data: z = (x - mean) / scale.
#pragma once

#include <Eigen/Core>

namespace voxfuse::outliers {

struct Standardiser {
  Eigen::VectorXd mean;   ///< per feature, in feature units
  Eigen::VectorXd scale;  ///< per feature, > 0: the training standard deviation, floored at min_scale
};

/// Mean and standard deviation of each column of `x` (rows = observations, >= 2 rows). Scales below `min_scale`
/// become min_scale so a feature that never varied in training does not turn rounding noise into huge scores.
/// @throw voxfuse::Error when x has fewer than 2 rows or min_scale <= 0.
Standardiser FitStandardiser(const Eigen::MatrixXd& x, double min_scale = 1e-3);

/// (x - mean) / scale row by row. @throw voxfuse::Error on a column-count mismatch.
Eigen::MatrixXd Standardise(const Standardiser& standardiser, const Eigen::MatrixXd& x);

}  // namespace voxfuse::outliers
