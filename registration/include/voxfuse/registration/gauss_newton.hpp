// The one robust Gauss-Newton step on SE(3) shared by point-to-SDF, point-to-point and point-to-plane.
//
// Perturbation convention: delta = (rho, phi) in R^6 (translation [m], rotation [rad]) applied on the LEFT in the
// target frame, T <- Exp(delta) * T. For a transformed point q = T p the Jacobian is dq/ddelta = [I, -[q]x].
#pragma once

#include <voxfuse/core/types.hpp>
#include <voxfuse/core/parallel.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace voxfuse {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Row6d = Eigen::Matrix<double, 1, 6>;

/// Normal equations H = sum w J^T J, b = sum w J^T r plus residual statistics.
struct LinearSystem {
  Matrix6d H = Matrix6d::Zero();
  Vector6d b = Vector6d::Zero();
  double sum_abs_residual = 0.0;  ///< over used rows [m]
  double sum_sq_residual = 0.0;   ///< over used rows [m^2]
  size_t rows = 0;                ///< scalar residual rows added
  size_t points = 0;              ///< points that contributed at least one row

  /// Adds one scalar residual r with Jacobian row J and IRLS weight w.
  void AddRow(const Row6d& J, double r, double w) {
    H.selfadjointView<Eigen::Upper>().rankUpdate(J.transpose(), w);
    b.noalias() += (w * r) * J.transpose();
    sum_abs_residual += std::abs(r);
    sum_sq_residual += r * r;
    ++rows;
  }
  /// Adds a 3-vector residual e at transformed point q (Jacobian J = [I, -[q]x]) with information matrix M
  /// (symmetric 3x3) and weight w: H += w J^T M J, b += w J^T M e. Statistics count |r_stat| once.
  void AddBlock(const Eigen::Vector3d& q, const Eigen::Matrix3d& M, const Eigen::Vector3d& e, double w, double r_stat) {
    // J^T M J with J = [I, -[q]x]: blocks M, M(-[q]x), ([q]x)M(-[q]x) written out to avoid 3x6 products.
    Eigen::Matrix3d Q;
    Q << 0, -q.z(), q.y(), q.z(), 0, -q.x(), -q.y(), q.x(), 0;
    const Eigen::Matrix3d MQ = M * Q;  // M [q]x
    H.topLeftCorner<3, 3>() += w * M;
    H.topRightCorner<3, 3>() -= w * MQ;
    H.bottomRightCorner<3, 3>() -= w * (Q * MQ);  // (-[q]x)^T M (-[q]x) = -[q]x M [q]x
    const Eigen::Vector3d Me = M * e;
    b.head<3>() += w * Me;
    b.tail<3>() += w * q.cross(Me);  // (-[q]x)^T M e = [q]x M e
    sum_abs_residual += std::abs(r_stat);
    sum_sq_residual += r_stat * r_stat;
    ++rows;
  }
  LinearSystem& operator+=(const LinearSystem& o) {
    H += o.H;
    b += o.b;
    sum_abs_residual += o.sum_abs_residual;
    sum_sq_residual += o.sum_sq_residual;
    rows += o.rows;
    points += o.points;
    return *this;
  }
  /// H with its lower triangle filled from the upper (AddRow updates only the upper triangle).
  Matrix6d FullHessian() const { return H.selfadjointView<Eigen::Upper>(); }
};

/// Jacobian row of a scalar residual g^T q (g = d r / d q) at transformed point q: g^T [I, -[q]x].
inline Row6d PointJacobianRow(const Eigen::Vector3d& g, const Eigen::Vector3d& q) {
  Row6d J;
  J.head<3>() = g.transpose();
  J.tail<3>() = q.cross(g).transpose();  // g^T (-[q]x) = (q x g)^T
  return J;
}

/// SE(3) exponential of delta = (rho, phi): rotation exp([phi]x), translation V(phi) rho.
Pose ExpSe3(const Vector6d& delta);

/// Solves H delta = -b with LDLT (a tiny relative damping keeps degenerate directions at zero).
/// Returns zero when the system is empty or not finite.
Vector6d SolveGaussNewton(const LinearSystem& system);

/// Builds a LinearSystem over items [0, count) in fixed chunks of `chunk` items, each accumulated separately and
/// summed in chunk order, so the result is bit-identical for any thread count.
/// `make_context()` is called once per thread (e.g. to create an SdfSampler); `add(context, i, system)` adds
/// item i's rows. num_threads 0 = OpenMP default, 1 = serial.
template <typename MakeContext, typename AddItem>
LinearSystem BuildLinearSystem(size_t count, int num_threads, MakeContext&& make_context, AddItem&& add,
                               size_t chunk = 1024) {
  const size_t num_chunks = (count + chunk - 1) / chunk;
  std::vector<LinearSystem> partial(num_chunks);
#ifdef _OPENMP
  const int threads = ThreadCount(num_threads);
#pragma omp parallel num_threads(threads) if (threads > 1 && num_chunks > 1)
#endif
  {
    auto context = make_context();
#ifdef _OPENMP
#pragma omp for schedule(dynamic, 1)
#endif
    for (long c = 0; c < static_cast<long>(num_chunks); ++c) {
      const size_t begin = static_cast<size_t>(c) * chunk;
      const size_t end = std::min(count, begin + chunk);
      for (size_t i = begin; i < end; ++i) add(context, i, partial[static_cast<size_t>(c)]);
    }
  }
  LinearSystem total;
  for (const LinearSystem& p : partial) total += p;
  return total;
}

/// Convergence test on one update: translation norm [m] and rotation angle [rad] both below thresholds.
inline bool SmallUpdate(const Vector6d& delta, double translation_eps_m, double rotation_eps_rad) {
  return delta.head<3>().norm() < translation_eps_m && delta.tail<3>().norm() < rotation_eps_rad;
}

}  // namespace voxfuse
