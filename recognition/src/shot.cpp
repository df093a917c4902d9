// SHOT: local reference frame + 32-volume histogram of normal cosines with quadrilinear interpolation.
//
// The binning follows PCL 1.13's SHOTEstimation so that descriptors are interchangeable: 10 cosine steps spread
// over 11 slots per volume (cos = 1 lands in slot 10; the cosine neighbour of slot 9 wraps to slot 0), volume
// index = 4 * azimuth_sector + 2 * outer_shell + upper_hemisphere, and the radial/elevation/azimuth
// interpolation weights are linear in distance, inclination angle and azimuth angle.
#include "voxfuse/recognition/shot.hpp"
#include <voxfuse/core/parallel.hpp>

#include "voxfuse/core/error.hpp"

#include <Eigen/Eigenvalues>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace voxfuse::recognition {
namespace {

constexpr int kCosineSteps = 10;          // cosine range [-1, 1] split into 10 steps ...
constexpr int kSlots = kCosineSteps + 1;  // ... held in 11 slots per volume
constexpr int kVolumes = 32;
constexpr double kPi = 3.14159265358979323846;
constexpr double kSector = kPi / 4.0;  // azimuth sector span (8 sectors)

struct Neighbour {
  Eigen::Vector3d offset;  // p - keypoint
  double dist;
};

/// Sign of an axis chosen so that most neighbour offsets have a non-negative projection on it; on a tie, the
/// five offsets around the median distance decide (as PCL's SHOTLocalReferenceFrameEstimation).
void Disambiguate(Eigen::Vector3d& axis, const std::vector<Neighbour>& nbrs) {
  int balance = 0;
  for (const Neighbour& n : nbrs) balance += n.offset.dot(axis) >= 0.0 ? 1 : -1;
  if (balance < 0) {
    axis = -axis;
  } else if (balance == 0) {
    std::vector<int> order(nbrs.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return nbrs[a].dist < nbrs[b].dist; });
    const int median = static_cast<int>(nbrs.size()) / 2;
    int positive = 0;
    for (int i = -2; i <= 2; ++i)
      if (nbrs[order[median - i]].offset.dot(axis) > 0.0) ++positive;
    if (positive < 3) axis = -axis;
  }
}

/// LRF rows x, y, z from the (R - d)-weighted covariance of the offsets; false when degenerate (< 5 offsets).
bool LocalFrame(const std::vector<Neighbour>& nbrs, double radius, Eigen::Matrix3d& lrf) {
  if (nbrs.size() < 5) return false;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double weight_sum = 0.0;
  for (const Neighbour& n : nbrs) {
    const double w = radius - n.dist;
    cov.noalias() += w * n.offset * n.offset.transpose();
    weight_sum += w;
  }
  if (!(weight_sum > 0.0)) return false;
  cov /= weight_sum;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  if (!solver.eigenvalues().allFinite()) return false;
  Eigen::Vector3d x = solver.eigenvectors().col(2);  // largest eigenvalue
  Eigen::Vector3d z = solver.eigenvectors().col(0);  // smallest eigenvalue
  Disambiguate(x, nbrs);
  Disambiguate(z, nbrs);
  lrf.row(0) = x.transpose();
  lrf.row(1) = z.cross(x).transpose();
  lrf.row(2) = z.transpose();
  return lrf.allFinite();
}

/// Adds one neighbour's vote (local coordinates l, distance d, cosine bin position in [0, 10]) to `hist`.
void Vote(const Eigen::Vector3d& l, double d, double bin, double radius, double* hist) {
  double x = l.x(), y = l.y(), z = l.z();
  if (std::abs(x) < 1e-30) x = 0.0;
  if (std::abs(y) < 1e-30) y = 0.0;
  if (std::abs(z) < 1e-30) z = 0.0;

  const bool has_azimuth = x != 0.0 || y != 0.0;
  const double azimuth = has_azimuth ? std::atan2(y, x) : -kPi;
  const int sector = std::min(7, static_cast<int>(std::floor((azimuth + kPi) / kSector)));
  const bool outer = d > 0.5 * radius;
  const int volume = 4 * sector + (outer ? 2 : 0) + (z > 0.0 ? 1 : 0);

  const int step = static_cast<int>(std::floor(bin + 0.5));
  const double frac = bin - step;  // in [-0.5, 0.5]
  double w = 1.0 - std::abs(frac);
  if (frac > 0.0)
    hist[volume * kSlots + (step + 1) % kCosineSteps] += frac;
  else
    hist[volume * kSlots + (step - 1 + kCosineSteps) % kCosineSteps] -= frac;

  // Radial: shells split at R/2, linear between the shell centres R/4 and 3R/4.
  if (outer) {
    const double t = (d - 0.75 * radius) / (0.5 * radius);
    if (d > 0.75 * radius) {
      w += 1.0 - t;
    } else {
      w += 1.0 + t;
      hist[(volume - 2) * kSlots + step] -= t;
    }
  } else {
    const double t = (d - 0.25 * radius) / (0.5 * radius);
    if (d < 0.25 * radius) {
      w += 1.0 + t;
    } else {
      w += 1.0 - t;
      hist[(volume + 2) * kSlots + step] += t;
    }
  }

  // Elevation: hemispheres, linear in the inclination between 45 and 135 degrees.
  const double inclination = std::acos(std::clamp(z / d, -1.0, 1.0));
  if (inclination > 0.5 * kPi || (std::abs(inclination - 0.5 * kPi) < 1e-30 && z <= 0.0)) {
    const double t = (inclination - 0.75 * kPi) / (0.5 * kPi);
    if (inclination > 0.75 * kPi) {
      w += 1.0 - t;
    } else {
      w += 1.0 + t;
      hist[(volume + 1) * kSlots + step] -= t;
    }
  } else {
    const double t = (inclination - 0.25 * kPi) / (0.5 * kPi);
    if (inclination < 0.25 * kPi) {
      w += 1.0 + t;
    } else {
      w += 1.0 - t;
      hist[(volume - 1) * kSlots + step] += t;
    }
  }

  // Azimuth: linear between adjacent sector centres (-7pi/8 + sector * pi/4).
  if (has_azimuth) {
    const double t = std::clamp((azimuth - (-7.0 * kPi / 8.0 + sector * kSector)) / kSector, -0.5, 0.5);
    if (t > 0.0) {
      w += 1.0 - t;
      hist[((volume + 4) % kVolumes) * kSlots + step] += t;
    } else {
      w += 1.0 + t;
      hist[((volume - 4 + kVolumes) % kVolumes) * kSlots + step] -= t;
    }
  }
  hist[volume * kSlots + step] += w;
}

}  // namespace

ShotResult ComputeShot(const PointCloud& surface, const std::vector<Eigen::Vector3d>& keypoints,
                       const ShotConfig& config) {
  Require(surface.HasNormals(), "ComputeShot: the surface cloud has no normals");
  const KdTree tree(surface.points);
  return ComputeShot(surface, tree, keypoints, config);
}

ShotResult ComputeShot(const PointCloud& surface, const KdTree& surface_tree,
                       const std::vector<Eigen::Vector3d>& keypoints, const ShotConfig& config) {
  Require(surface.HasNormals(), "ComputeShot: the surface cloud has no normals");
  Require(config.support_radius_m > 0.0, "ComputeShot: support_radius_m must be > 0");
  const double radius = config.support_radius_m;
  const int n = static_cast<int>(keypoints.size());
  const float nanf = std::numeric_limits<float>::quiet_NaN();
  ShotResult result;
  result.descriptors.resize(n);
  result.lrfs.assign(n, Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  std::vector<char> valid(n, 0);
  const int threads = ThreadCount(config.num_threads);

#pragma omp parallel num_threads(threads)
  {
    std::vector<int> idx;
    std::vector<double> sq;
    std::vector<Neighbour> nbrs;
    std::vector<int> nbr_point;
    double hist[kShotSize];
#pragma omp for schedule(dynamic, 16)
    for (int k = 0; k < n; ++k) {
      ShotDescriptor& desc = result.descriptors[k];
      desc.fill(nanf);
      const Eigen::Vector3d& c = keypoints[k];
      if (!c.allFinite()) continue;
      surface_tree.RadiusSearch(c, radius, idx, sq);
      nbrs.clear();
      nbr_point.clear();
      for (size_t j = 0; j < idx.size(); ++j) {
        const Eigen::Vector3d offset = surface.points[idx[j]] - c;
        if (offset.x() == 0.0 && offset.y() == 0.0 && offset.z() == 0.0) continue;  // the keypoint itself
        nbrs.push_back({offset, std::sqrt(sq[j])});
        nbr_point.push_back(idx[j]);
      }
      Eigen::Matrix3d lrf;
      if (!LocalFrame(nbrs, radius, lrf)) continue;
      const Eigen::Vector3d z_axis = lrf.row(2).transpose();
      std::fill(hist, hist + kShotSize, 0.0);
      for (size_t j = 0; j < nbrs.size(); ++j) {
        const Eigen::Vector3d& normal = surface.normals[nbr_point[j]];
        if (!normal.allFinite() || nbrs[j].dist < 1e-15) continue;
        const double cosine = std::clamp(normal.dot(z_axis), -1.0, 1.0);
        Vote(lrf * nbrs[j].offset, nbrs[j].dist, 0.5 * (1.0 + cosine) * kCosineSteps, radius, hist);
      }
      double norm = 0.0;
      for (double h : hist) norm += h * h;
      norm = std::sqrt(norm);
      if (!(norm > 0.0)) continue;
      for (int b = 0; b < kShotSize; ++b) desc[b] = static_cast<float>(hist[b] / norm);
      result.lrfs[k] = lrf;
      valid[k] = 1;
    }
  }
  result.valid.assign(valid.begin(), valid.end());
  result.num_valid = static_cast<int>(std::count(valid.begin(), valid.end(), 1));
  return result;
}

}  // namespace voxfuse::recognition
