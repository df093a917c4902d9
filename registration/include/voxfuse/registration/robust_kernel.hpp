// M-estimator weights for iteratively reweighted least squares.
#pragma once

#include <cmath>

namespace voxfuse {

enum class RobustKernelType {
  kNone,   ///< plain least squares: weight 1
  kHuber,  ///< quadratic within the scale, linear beyond: weight min(1, scale / |r|)
  kTukey,  ///< biweight: (1 - (r / scale)^2)^2 within the scale, 0 beyond (rejects outliers)
};

struct RobustKernel {
  RobustKernelType type = RobustKernelType::kHuber;
  double scale_m = 0.01;  ///< residual scale [m] (Huber's delta, Tukey's c)

  /// IRLS weight of a residual r [m]; in [0, 1].
  double Weight(double r) const {
    const double a = std::abs(r);
    switch (type) {
      case RobustKernelType::kNone:
        return 1.0;
      case RobustKernelType::kHuber:
        return a <= scale_m ? 1.0 : scale_m / a;
      case RobustKernelType::kTukey: {
        if (a >= scale_m) return 0.0;
        const double u = 1.0 - (a / scale_m) * (a / scale_m);
        return u * u;
      }
    }
    return 1.0;
  }
};

}  // namespace voxfuse
