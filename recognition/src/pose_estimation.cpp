#include <voxfuse/recognition/pose_estimation.hpp>
#include <voxfuse/core/parallel.hpp>

#include <voxfuse/core/error.hpp>

#include <Eigen/SVD>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace voxfuse::recognition {

namespace {

// SplitMix64: a counter-based generator, so iteration i draws the same triple on any thread.
std::uint64_t Mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

struct Hypothesis {
  size_t inliers = 0;
  double cost = std::numeric_limits<double>::infinity();
  long long iteration = -1;
  Pose T = Pose::Identity();

  bool BetterThan(const Hypothesis& o) const {
    if (inliers != o.inliers) return inliers > o.inliers;
    if (cost != o.cost) return cost < o.cost;
    return iteration >= 0 && (o.iteration < 0 || iteration < o.iteration);
  }
};

}  // namespace

std::optional<Pose> FitRigidTransform(const std::vector<Eigen::Vector3d>& source,
                                      const std::vector<Eigen::Vector3d>& target, const std::vector<double>& weights) {
  Require(source.size() == target.size(), "FitRigidTransform: source and target sizes differ");
  Require(weights.empty() || weights.size() == source.size(), "FitRigidTransform: weights size differs");
  if (source.size() < 3) return std::nullopt;
  double wsum = 0.0;
  Eigen::Vector3d cs = Eigen::Vector3d::Zero(), ct = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < source.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    wsum += w;
    cs += w * source[i];
    ct += w * target[i];
  }
  if (!(wsum > 0.0)) return std::nullopt;
  cs /= wsum;
  ct /= wsum;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();  // cross-covariance sum w (p - cs)(q - ct)^T
  for (size_t i = 0; i < source.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    H += w * (source[i] - cs) * (target[i] - ct).transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  // Collinear (or coincident) points leave a rotation about their line undetermined.
  if (!(sv(1) > 1e-12 * std::max(1.0, sv(0)))) return std::nullopt;
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0.0) D(2, 2) = -1.0;
  const Eigen::Matrix3d R = svd.matrixV() * D * svd.matrixU().transpose();
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = ct - R * cs;
  return T;
}

RansacResult EstimatePoseRansac(const std::vector<Eigen::Vector3d>& model_points,
                                const std::vector<Eigen::Vector3d>& scene_points,
                                const std::vector<Correspondence>& correspondences, const RansacConfig& config,
                                const std::vector<size_t>& subset) {
  Require(config.inlier_threshold_m > 0.0, "EstimatePoseRansac: inlier_threshold_m must be positive");
  std::vector<size_t> ids = subset;
  if (ids.empty()) {
    ids.resize(correspondences.size());
    std::iota(ids.begin(), ids.end(), size_t{0});
  }
  std::vector<Eigen::Vector3d> m(ids.size()), s(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) {
    Require(ids[i] < correspondences.size(), "EstimatePoseRansac: subset index out of range");
    const auto& c = correspondences[ids[i]];
    Require(c.model_index < model_points.size() && c.scene_index < scene_points.size(),
            "EstimatePoseRansac: correspondence index out of range");
    m[i] = model_points[c.model_index];
    s[i] = scene_points[c.scene_index];
  }
  RansacResult result;
  const size_t n = ids.size();
  if (n < 3) return result;
  const double thr2 = config.inlier_threshold_m * config.inlier_threshold_m;
  const double min_d2 = config.min_sample_distance_m * config.min_sample_distance_m;

  auto score = [&](const Pose& T, Hypothesis& h) {
    h.inliers = 0;
    h.cost = 0.0;
    for (size_t i = 0; i < n; ++i) {
      const double r2 = (T * m[i] - s[i]).squaredNorm();
      if (r2 < thr2) {
        ++h.inliers;
        h.cost += r2;
      } else {
        h.cost += thr2;  // truncated quadratic (MSAC) so ties in count prefer tighter fits
      }
    }
  };

  const int threads = ThreadCount(config.num_threads);
  const long long iters = std::max(1, config.max_iterations);
  const size_t stop_count =
      static_cast<size_t>(std::ceil(std::clamp(config.early_stop_inlier_ratio, 0.0, 1.0) * static_cast<double>(n)));
  std::vector<Hypothesis> best_per_thread(threads);
  long long evaluated = 0;
  bool stop = false;
  // Blocks of iterations so early stopping is deterministic: the stop test runs between blocks.
  const long long block = 256;
  for (long long start = 0; start < iters && !stop; start += block) {
    const long long end = std::min(iters, start + block);
#pragma omp parallel for num_threads(threads) schedule(static)
    for (long long it = start; it < end; ++it) {
      Hypothesis& best = best_per_thread[omp_get_thread_num()];
      std::uint64_t state = Mix(config.seed * 0x100000001B3ull + static_cast<std::uint64_t>(it));
      size_t a = state % n;
      state = Mix(state);
      size_t b = state % n;
      state = Mix(state);
      size_t c = state % n;
      if (a == b || b == c || a == c) continue;
      // Rigid motions preserve distances: reject inconsistent or tiny triples before fitting.
      const size_t tri[3][2] = {{a, b}, {b, c}, {a, c}};
      bool ok = true;
      for (const auto& p : tri) {
        const double dm = (m[p[0]] - m[p[1]]).norm();
        const double ds = (s[p[0]] - s[p[1]]).norm();
        if (dm * dm < min_d2 || std::abs(dm - ds) > 2.0 * config.inlier_threshold_m) ok = false;
      }
      if (!ok) continue;
      const auto T = FitRigidTransform({m[a], m[b], m[c]}, {s[a], s[b], s[c]});
      if (!T) continue;
      Hypothesis h;
      h.iteration = it;
      h.T = *T;
      score(h.T, h);
      if (h.BetterThan(best)) best = h;
    }
    evaluated = end;
    for (const auto& h : best_per_thread)
      if (h.inliers >= stop_count && h.iteration >= 0) stop = true;
  }
  Hypothesis best;
  for (const auto& h : best_per_thread)
    if (h.BetterThan(best)) best = h;
  result.iterations = static_cast<int>(evaluated);
  if (best.iteration < 0 || best.inliers < 3) return result;

  Pose T = best.T;
  std::vector<size_t> inl;
  for (int round = 0; round < 3; ++round) {
    inl.clear();
    std::vector<Eigen::Vector3d> src, dst;
    for (size_t i = 0; i < n; ++i)
      if ((T * m[i] - s[i]).squaredNorm() < thr2) {
        inl.push_back(i);
        src.push_back(m[i]);
        dst.push_back(s[i]);
      }
    if (round == 2) break;
    const auto refit = FitRigidTransform(src, dst);
    if (!refit) break;
    T = *refit;
  }
  if (inl.size() < std::max<size_t>(3, config.min_inliers)) return result;
  double sum = 0.0;
  for (size_t i : inl) sum += (T * m[i] - s[i]).squaredNorm();
  result.success = true;
  result.T_scene_model = T;
  result.inlier_rmse_m = std::sqrt(sum / static_cast<double>(inl.size()));
  for (size_t i : inl) result.inliers.push_back(ids[i]);
  return result;
}

}  // namespace voxfuse::recognition
