// SIFT 3D: difference-of-Gaussians scale space of a per-point scalar on voxel-downsampled octaves.
#include "voxfuse/recognition/keypoints.hpp"

#include "keypoint_support.hpp"
#include "voxfuse/core/error.hpp"
#include "voxfuse/core/normals.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <cmath>
#include <cstdint>
#include <map>

namespace voxfuse::recognition {
namespace {

/// Per-point scalar; NaN where undefined.
std::vector<double> Signal(const PointCloud& cloud, const Sift3DConfig& config) {
  const size_t n = cloud.points.size();
  std::vector<double> f(n, std::numeric_limits<double>::quiet_NaN());
  switch (config.signal) {
    case Sift3DSignal::kZ:
      for (size_t i = 0; i < n; ++i) f[i] = cloud.points[i].z();
      break;
    case Sift3DSignal::kLuminance:
      Require(cloud.colors.size() == n && n > 0, "Sift3D: luminance signal needs cloud colors");
      for (size_t i = 0; i < n; ++i) f[i] = cloud.colors[i].cast<double>().mean();
      break;
    case Sift3DSignal::kCurvature: {
      PointCloud tmp;
      tmp.points = cloud.points;
      const NormalEstimationResult r =
          EstimateNormals(tmp, NormalEstimationConfig{config.signal_radius_m, 0, config.num_threads});
      for (size_t i = 0; i < n; ++i) f[i] = r.curvature[i];
      break;
    }
  }
  return f;
}

struct Octave {
  std::vector<Eigen::Vector3d> points;
  std::vector<double> signal;
};

/// Voxel-grid average of positions and signal; cells ordered by their integer coordinates (deterministic).
Octave Downsample(const PointCloud& cloud, const std::vector<double>& f, double voxel) {
  struct Acc {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    double f = 0.0;
    int n = 0;
  };
  std::map<std::array<std::int64_t, 3>, Acc> cells;
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    const Eigen::Vector3d& p = cloud.points[i];
    if (!p.allFinite() || !std::isfinite(f[i])) continue;
    const std::array<std::int64_t, 3> key{static_cast<std::int64_t>(std::floor(p.x() / voxel)),
                                          static_cast<std::int64_t>(std::floor(p.y() / voxel)),
                                          static_cast<std::int64_t>(std::floor(p.z() / voxel))};
    Acc& a = cells[key];
    a.p += p;
    a.f += f[i];
    ++a.n;
  }
  Octave o;
  for (const auto& [key, a] : cells) {
    o.points.push_back(a.p / a.n);
    o.signal.push_back(a.f / a.n);
  }
  return o;
}

}  // namespace

std::vector<int> Sift3D(const PointCloud& cloud, const Sift3DConfig& config) {
  Require(config.min_scale_m > 0.0, "Sift3D: min_scale_m must be > 0");
  Require(config.num_octaves >= 1, "Sift3D: num_octaves must be >= 1");
  Require(config.scales_per_octave >= 1, "Sift3D: scales_per_octave must be >= 1");
  Require(config.min_contrast >= 0.0, "Sift3D: min_contrast must be >= 0");
  Require(config.signal != Sift3DSignal::kCurvature || config.signal_radius_m > 0.0,
          "Sift3D: signal_radius_m must be > 0");
  const int threads = detail::Threads(config.num_threads);
  const std::vector<double> f = Signal(cloud, config);
  const KdTree input_tree(cloud.points);
  const int num_scales = config.scales_per_octave + 3;  // s = -1 .. S + 1
  std::vector<int> out;

  for (int oct = 0; oct < config.num_octaves; ++oct) {
    const double voxel = config.min_scale_m * std::pow(2.0, oct);
    const Octave o = Downsample(cloud, f, voxel);
    const int m = static_cast<int>(o.points.size());
    if (m < 10) break;
    const KdTree tree(o.points);
    std::vector<double> sigma(num_scales);
    for (int s = 0; s < num_scales; ++s) sigma[s] = voxel * std::pow(2.0, (s - 1.0) / config.scales_per_octave);

    // Gaussian smoothing at every scale from one search of radius 3 sigma_max per point.
    std::vector<std::vector<double>> smooth(num_scales, std::vector<double>(m, 0.0));
#pragma omp parallel num_threads(threads)
    {
      std::vector<int> idx;
      std::vector<double> sq;
#pragma omp for schedule(dynamic, 128)
      for (int i = 0; i < m; ++i) {
        tree.RadiusSearch(o.points[i], 3.0 * sigma.back(), idx, sq);
        for (int s = 0; s < num_scales; ++s) {
          const double r2 = 9.0 * sigma[s] * sigma[s];
          const double inv = -0.5 / (sigma[s] * sigma[s]);
          double num = 0.0, den = 0.0;
          for (size_t j = 0; j < idx.size(); ++j) {
            if (sq[j] > r2) continue;
            const double w = std::exp(sq[j] * inv);
            num += w * o.signal[idx[j]];
            den += w;
          }
          smooth[s][i] = num / den;  // den >= 1: the point itself is in its neighbourhood
        }
      }
    }
    std::vector<std::vector<double>> dog(num_scales - 1, std::vector<double>(m));
    for (int s = 0; s + 1 < num_scales; ++s)
      for (int i = 0; i < m; ++i) dog[s][i] = smooth[s + 1][i] - smooth[s][i];

    // Strict extrema over the spatial neighbours in this and the adjacent DoG layers.
    std::vector<char> is_key(m, 0);
#pragma omp parallel num_threads(threads)
    {
      std::vector<int> idx;
      std::vector<double> sq;
#pragma omp for schedule(dynamic, 128)
      for (int i = 0; i < m; ++i) {
        tree.RadiusSearch(o.points[i], 2.0 * voxel, idx, sq);
        if (idx.size() < 4) continue;
        for (int s = 1; s + 1 < static_cast<int>(dog.size()) && !is_key[i]; ++s) {
          const double v = dog[s][i];
          if (std::abs(v) < config.min_contrast) continue;
          bool is_max = true, is_min = true;
          for (int ds = -1; ds <= 1 && (is_max || is_min); ++ds) {
            for (int j : idx) {
              if (ds == 0 && j == i) continue;
              const double u = dog[s + ds][j];
              is_max = is_max && v > u;
              is_min = is_min && v < u;
            }
          }
          if (is_max || is_min) is_key[i] = 1;
        }
      }
    }
    for (int i = 0; i < m; ++i)
      if (is_key[i]) out.push_back(input_tree.Nearest(o.points[i]));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace voxfuse::recognition
