// PCA normals: smallest-eigenvalue eigenvector of each neighbourhood's covariance, oriented to a viewpoint.
#include "voxfuse/core/normals.hpp"

#include "voxfuse/core/error.hpp"
#include "voxfuse/core/parallel.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace voxfuse {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Sum and scatter of the offsets d = q - p of a point's neighbours, and their count.
struct Moments {
  double x = 0, y = 0, z = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;  // sums of d and of d d^T
  size_t count = 0;
  void Add(const Eigen::Vector3d& d) {
    x += d.x();
    y += d.y();
    z += d.z();
    xx += d.x() * d.x();
    xy += d.x() * d.y();
    xz += d.x() * d.z();
    yy += d.y() * d.y();
    yz += d.y() * d.z();
    zz += d.z() * d.z();
    ++count;
  }
};

/// Covariance about the neighbourhood mean from a point's moments (offsets are taken from the point itself for
/// numerical accuracy far from the origin); NaN with fewer than 3 neighbours.
Eigen::Matrix3d CovarianceOf(const Moments& m) {
  if (m.count < 3) return Eigen::Matrix3d::Constant(kNaN);
  const double inv = 1.0 / static_cast<double>(m.count);
  const Eigen::Vector3d mean = Eigen::Vector3d(m.x, m.y, m.z) * inv;
  Eigen::Matrix3d sum_sq;
  sum_sq << m.xx, m.xy, m.xz, m.xy, m.yy, m.yz, m.xz, m.yz, m.zz;
  return sum_sq * inv - mean * mean.transpose();
}

/// Normal (oriented to vp) and surface variation from a point's moments; false when PCA fails.
bool NormalFromMoments(const Moments& m, const Eigen::Vector3d& p, const Eigen::Vector3d& vp, Eigen::Vector3d& normal,
                       float& curvature) {
  const LocalPca pca = PcaOfCovariance(CovarianceOf(m));
  if (!pca.valid()) return false;
  normal = pca.normal;
  if (normal.dot(vp - p) < 0.0) normal = -normal;
  const double trace = pca.eigenvalues.sum();
  curvature = trace > 0.0 ? static_cast<float>(pca.eigenvalues[0] / trace) : 0.0f;
  return true;
}

/// Point i's normal and curvature from its neighbourhood moments; false (left NaN) when degenerate.
bool StoreNormal(const Moments& m, const Eigen::Vector3d& p, const Eigen::Vector3d& vp, size_t i, PointCloud& cloud,
                 NormalEstimationResult& result) {
  Eigen::Vector3d normal;
  float curvature = 0.0f;
  if (!NormalFromMoments(m, p, vp, normal, curvature)) return false;
  cloud.normals[i] = normal;
  result.curvature[i] = curvature;
  return true;
}

/// All-neighbours-within-radius normals on a uniform grid of cells one radius wide: points sorted by cell, each
/// cell's 27-cell neighbourhood gathered once for all of its points (no per-point tree search or sort).
NormalEstimationResult GridNormals(PointCloud& cloud, const NormalEstimationConfig& config, const Eigen::Vector3d& vp) {
  const size_t n = cloud.points.size();
  cloud.normals.assign(n, Eigen::Vector3d::Constant(kNaN));
  NormalEstimationResult result;
  result.curvature.assign(n, std::numeric_limits<float>::quiet_NaN());
  const double r = config.radius_m, r2 = r * r;
  // Cell keys packed into 64 bits (21 bits per axis, offset so that negative cells stay ordered).
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  for (const auto& p : cloud.points)
    if (p.allFinite()) lo = lo.cwiseMin(p);
  constexpr std::int64_t kAxis = 1 << 21;
  auto cell_of = [&](const Eigen::Vector3d& p) {
    return Eigen::Array3i(static_cast<int>(std::floor((p.x() - lo.x()) / r)),
                          static_cast<int>(std::floor((p.y() - lo.y()) / r)),
                          static_cast<int>(std::floor((p.z() - lo.z()) / r)));
  };
  auto key_of = [&](const Eigen::Array3i& c) {
    return (static_cast<std::int64_t>(c.x()) * kAxis + c.y()) * kAxis + c.z();
  };
  std::vector<std::pair<std::int64_t, int>> keyed;
  keyed.reserve(n);
  int num_invalid = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = cloud.points[i];
    if (!p.allFinite()) {
      ++num_invalid;
      continue;
    }
    const Eigen::Array3i c = cell_of(p);
    Require((c < kAxis - 1).all(), "EstimateNormals: the cloud spans more than 2^21 radii");
    keyed.push_back({key_of(c), static_cast<int>(i)});
  }
  std::sort(keyed.begin(), keyed.end());
  // Cells: sorted unique keys and their [begin, end) ranges in `keyed`.
  std::vector<std::int64_t> cell_key;
  std::vector<size_t> cell_begin;
  for (size_t a = 0; a < keyed.size(); ++a)
    if (a == 0 || keyed[a].first != keyed[a - 1].first) {
      cell_key.push_back(keyed[a].first);
      cell_begin.push_back(a);
    }
  cell_begin.push_back(keyed.size());
  std::vector<Eigen::Vector3d> sorted(keyed.size());
  for (size_t a = 0; a < keyed.size(); ++a) sorted[a] = cloud.points[static_cast<size_t>(keyed[a].second)];

  const long long cells = static_cast<long long>(cell_key.size());
  const int threads = ThreadCount(config.num_threads);
#pragma omp parallel num_threads(threads) reduction(+ : num_invalid)
  {
    std::vector<std::pair<size_t, size_t>> ranges;
    std::vector<Moments> moments;
#pragma omp for schedule(dynamic, 64)
    for (long long c = 0; c < cells; ++c) {
      const size_t begin = cell_begin[c], end = cell_begin[c + 1];
      const Eigen::Array3i cc = cell_of(sorted[begin]);
      ranges.clear();
      // For each of the 9 (dx, dy) columns the cells dz = -1..1 have consecutive keys, so their points are one
      // contiguous range of `sorted`.
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy) {
          const Eigen::Array3i nc = cc + Eigen::Array3i(dx, dy, -1);
          if (nc.x() < 0 || nc.y() < 0) continue;
          const std::int64_t k_lo = key_of(Eigen::Array3i(nc.x(), nc.y(), std::max(0, nc.z())));
          const std::int64_t k_hi = key_of(nc) + 2;
          const auto first = std::lower_bound(cell_key.begin(), cell_key.end(), k_lo);
          const auto last = std::upper_bound(first, cell_key.end(), k_hi);
          if (first == last) continue;
          ranges.push_back({cell_begin[static_cast<size_t>(first - cell_key.begin())],
                            cell_begin[static_cast<size_t>(last - cell_key.begin())]});
        }
      moments.assign(end - begin, Moments{});
      for (const auto& [nb, ne] : ranges)
        for (size_t b = nb; b < ne; ++b) {
          const Eigen::Vector3d& q = sorted[b];
          for (size_t a = begin; a < end; ++a) {
            const Eigen::Vector3d d = q - sorted[a];
            if (d.squaredNorm() <= r2) moments[a - begin].Add(d);
          }
        }
      for (size_t a = begin; a < end; ++a)
        if (!StoreNormal(moments[a - begin], sorted[a], vp, static_cast<size_t>(keyed[a].second), cloud, result))
          ++num_invalid;
    }
  }
  result.num_invalid = num_invalid;
  return result;
}

/// The given viewpoint, else the cloud's sensor position, else the origin.
Eigen::Vector3d ViewpointOf(const PointCloud& cloud, const std::optional<Eigen::Vector3d>& viewpoint) {
  if (viewpoint) return *viewpoint;
  return cloud.T_cloud_sensor ? Eigen::Vector3d(cloud.T_cloud_sensor->translation()) : Eigen::Vector3d::Zero();
}

}  // namespace

LocalPca PcaOfCovariance(const Eigen::Matrix3d& covariance) {
  LocalPca out{Eigen::Vector3d::Constant(kNaN), Eigen::Matrix3d::Constant(kNaN), Eigen::Vector3d::Constant(kNaN),
               Eigen::Matrix3d::Constant(kNaN)};
  if (!covariance.allFinite()) return out;
  // Closed form: several times cheaper than the iterative solver and as accurate for a surface patch's normal.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(covariance);
  const Eigen::Matrix3d axes = solver.eigenvectors();
  if (!axes.col(0).allFinite()) return out;
  out.normal = axes.col(0);
  out.covariance = covariance;
  out.eigenvalues = solver.eigenvalues().cwiseMax(0.0);
  out.axes = axes;
  return out;
}

LocalPca PcaOfNeighbours(const std::vector<Eigen::Vector3d>& points, const std::vector<int>& indices,
                         const Eigen::Vector3d& centre) {
  Moments m;
  for (int j : indices) m.Add(points[static_cast<size_t>(j)] - centre);
  return PcaOfCovariance(CovarianceOf(m));
}

void OrientNormalsTowards(PointCloud& cloud, const Eigen::Vector3d& viewpoint) {
  for (size_t i = 0; i < cloud.normals.size() && i < cloud.points.size(); ++i) {
    Eigen::Vector3d& n = cloud.normals[i];
    if (n.allFinite() && n.dot(viewpoint - cloud.points[i]) < 0.0) n = -n;
  }
}

NormalEstimationResult EstimateNormals(PointCloud& cloud, const NormalEstimationConfig& config,
                                       const std::optional<Eigen::Vector3d>& viewpoint) {
  Require(config.radius_m > 0.0, "EstimateNormals: radius_m must be > 0");
  Require(config.max_neighbors >= 0, "EstimateNormals: max_neighbors must be >= 0");
  if (config.max_neighbors == 0) return GridNormals(cloud, config, ViewpointOf(cloud, viewpoint));
  const KdTree tree(cloud.points);
  return EstimateNormals(cloud, tree, config, viewpoint);
}

NormalEstimationResult EstimateNormals(PointCloud& cloud, const KdTree& tree, const NormalEstimationConfig& config,
                                       const std::optional<Eigen::Vector3d>& viewpoint) {
  Require(config.radius_m > 0.0, "EstimateNormals: radius_m must be > 0");
  Require(config.max_neighbors >= 0, "EstimateNormals: max_neighbors must be >= 0");
  const Eigen::Vector3d vp = ViewpointOf(cloud, viewpoint);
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
      Moments m;
      for (int j : idx) m.Add(cloud.points[j] - p);
      if (!StoreNormal(m, p, vp, static_cast<size_t>(i), cloud, result)) ++num_invalid;
    }
  }
  result.num_invalid = num_invalid;
  return result;
}

}  // namespace voxfuse
