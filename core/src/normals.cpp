// PCA normals: smallest-eigenvalue eigenvector of each neighbourhood's covariance, oriented to a viewpoint.
#include "voxfuse/core/normals.hpp"

#include "voxfuse/core/error.hpp"
#include "voxfuse/core/parallel.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <limits>

namespace voxfuse {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

void OrientNormalsTowards(PointCloud& cloud, const Eigen::Vector3d& viewpoint) {
  for (size_t i = 0; i < cloud.normals.size() && i < cloud.points.size(); ++i) {
    Eigen::Vector3d& n = cloud.normals[i];
    if (n.allFinite() && n.dot(viewpoint - cloud.points[i]) < 0.0) n = -n;
  }
}

NormalEstimationResult EstimateNormals(PointCloud& cloud, const NormalEstimationConfig& config,
                                       const std::optional<Eigen::Vector3d>& viewpoint) {
  const KdTree tree(cloud.points);
  return EstimateNormals(cloud, tree, config, viewpoint);
}

NormalEstimationResult EstimateNormals(PointCloud& cloud, const KdTree& tree, const NormalEstimationConfig& config,
                                       const std::optional<Eigen::Vector3d>& viewpoint) {
  Require(config.radius_m > 0.0, "EstimateNormals: radius_m must be > 0");
  Require(config.max_neighbors >= 0, "EstimateNormals: max_neighbors must be >= 0");
  const Eigen::Vector3d vp = viewpoint          ? *viewpoint
                             : cloud.T_cloud_sensor ? Eigen::Vector3d(cloud.T_cloud_sensor->translation())
                                                    : Eigen::Vector3d::Zero();
  const int n = static_cast<int>(cloud.points.size());
  cloud.normals.assign(n, Eigen::Vector3d::Constant(kNaN));
  NormalEstimationResult result;
  result.curvature.assign(n, std::numeric_limits<float>::quiet_NaN());
  const int threads = ThreadCount(config.num_threads);
  int num_invalid = 0;

#pragma omp parallel num_threads(threads) reduction(+ : num_invalid)
  {
    std::vector<int> idx;
    std::vector<double> sq;
#pragma omp for schedule(dynamic, 256)
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d& p = cloud.points[i];
      if (!p.allFinite()) {
        ++num_invalid;
        continue;
      }
      if (config.max_neighbors > 0) {
        tree.Knn(p, config.max_neighbors, idx, sq);
        const double r2 = config.radius_m * config.radius_m;
        const auto cut = std::find_if(sq.begin(), sq.end(), [r2](double d2) { return d2 > r2; });
        idx.resize(cut - sq.begin());
      } else {
        tree.RadiusSearch(p, config.radius_m, idx, sq);
      }
      if (idx.size() < 3) {
        ++num_invalid;
        continue;
      }
      // Covariance about the neighbourhood mean; shift by p first for numerical accuracy far from the origin.
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      Eigen::Matrix3d sum_sq = Eigen::Matrix3d::Zero();
      for (int j : idx) {
        const Eigen::Vector3d d = cloud.points[j] - p;
        sum += d;
        sum_sq.noalias() += d * d.transpose();
      }
      const double inv = 1.0 / static_cast<double>(idx.size());
      const Eigen::Vector3d mean = sum * inv;
      const Eigen::Matrix3d cov = sum_sq * inv - mean * mean.transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
      const Eigen::Vector3d evals = solver.eigenvalues().cwiseMax(0.0);  // ascending
      Eigen::Vector3d normal = solver.eigenvectors().col(0);
      if (!normal.allFinite()) {
        ++num_invalid;
        continue;
      }
      if (normal.dot(vp - p) < 0.0) normal = -normal;
      cloud.normals[i] = normal;
      const double trace = evals.sum();
      result.curvature[i] = trace > 0.0 ? static_cast<float>(evals[0] / trace) : 0.0f;
    }
  }
  result.num_invalid = num_invalid;
  return result;
}

}  // namespace voxfuse
