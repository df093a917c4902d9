// SIFT 3D: difference-of-Gaussians scale space of a per-point scalar on pose-independent subsampled octaves.
#include "voxfuse/recognition/keypoints.hpp"

#include "keypoint_support.hpp"
#include "voxfuse/core/error.hpp"
#include "voxfuse/core/normals.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <cmath>
#include <cstdint>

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
      NormalEstimationConfig normals;
      normals.radius_m = config.signal_radius_m;
      normals.num_threads = config.num_threads;
      const NormalEstimationResult r = EstimateNormals(tmp, normals);
      for (size_t i = 0; i < n; ++i) f[i] = r.curvature[i];
      break;
    }
  }
  return f;
}

struct Octave {
  std::vector<int> index;  // input index of each sample
  std::vector<Eigen::Vector3d> points;
  std::vector<double> signal;
};

/// Samples at least `spacing` apart, taken greedily in index order (a point is taken unless an earlier sample lies
/// within `spacing`): unlike a voxel grid this does not depend on the cloud's pose. The sample's signal is the mean
/// over the input points within spacing / 2.
Octave Subsample(const PointCloud& cloud, const std::vector<double>& f, const KdTree& tree, double spacing) {
  const size_t n = cloud.points.size();
  std::vector<char> covered(n, 0);
  std::vector<int> idx;
  std::vector<double> sq;
  Octave o;
  for (size_t i = 0; i < n; ++i) {
    if (covered[i] || !cloud.points[i].allFinite() || !std::isfinite(f[i])) continue;
    tree.RadiusSearch(cloud.points[i], spacing, idx, sq);
    double sum = 0.0;
    int count = 0;
    for (size_t j = 0; j < idx.size(); ++j) {
      covered[idx[j]] = 1;
      if (sq[j] <= 0.25 * spacing * spacing && std::isfinite(f[idx[j]])) {
        sum += f[idx[j]];
        ++count;
      }
    }
    o.index.push_back(static_cast<int>(i));
    o.points.push_back(cloud.points[i]);
    o.signal.push_back(sum / count);  // count >= 1: the point itself
  }
  return o;
}

/// Gaussian-weighted mean of `signal` over the neighbours (idx, squared distances sq) within 3 sigma.
double Smooth(const std::vector<int>& idx, const std::vector<double>& sq, const std::vector<double>& signal,
              double sigma) {
  const double r2 = 9.0 * sigma * sigma;
  const double inv = -0.5 / (sigma * sigma);
  double num = 0.0, den = 0.0;
  for (size_t j = 0; j < idx.size(); ++j) {
    if (sq[j] > r2) continue;
    const double w = std::exp(sq[j] * inv);
    num += w * signal[idx[j]];
    den += w;
  }
  return den > 0.0 ? num / den : std::numeric_limits<double>::quiet_NaN();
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
    const double spacing = config.min_scale_m * std::pow(2.0, oct);
    const Octave o = Subsample(cloud, f, input_tree, spacing);
    const int m = static_cast<int>(o.points.size());
    if (m < 10) break;
    const KdTree tree(o.points);
    std::vector<double> sigma(num_scales);
    for (int s = 0; s < num_scales; ++s) sigma[s] = spacing * std::pow(2.0, (s - 1.0) / config.scales_per_octave);

    // Gaussian smoothing at every scale from one search of radius 3 sigma_max per point.
    std::vector<std::vector<double>> smooth(num_scales, std::vector<double>(m, 0.0));
#pragma omp parallel num_threads(threads)
    {
      std::vector<int> idx;
      std::vector<double> sq;
#pragma omp for schedule(dynamic, 128)
      for (int i = 0; i < m; ++i) {
        tree.RadiusSearch(o.points[i], 3.0 * sigma.back(), idx, sq);
        // The point itself is always a neighbour, so every smoothing is defined.
        for (int s = 0; s < num_scales; ++s) smooth[s][i] = Smooth(idx, sq, o.signal, sigma[s]);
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
        tree.RadiusSearch(o.points[i], 2.0 * spacing, idx, sq);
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
          if (is_max || is_min) is_key[i] = static_cast<char>(s + 1);  // remember the layer
        }
      }
    }
    // Localisation below the sample spacing: among the input points within one spacing of the extremum sample,
    // keep the one where the DoG (evaluated from the octave's samples) is most extreme.
    std::vector<int> located(m, -1);
#pragma omp parallel num_threads(threads)
    {
      std::vector<int> cand, idx;
      std::vector<double> sq, csq;
#pragma omp for schedule(dynamic, 8)
      for (int i = 0; i < m; ++i) {
        if (!is_key[i]) continue;
        const int s = is_key[i] - 1;
        const double sign = dog[s][i] >= 0.0 ? 1.0 : -1.0;
        input_tree.RadiusSearch(o.points[i], spacing, cand, csq);
        double best = -std::numeric_limits<double>::infinity();
        for (int c : cand) {
          if (!std::isfinite(f[c])) continue;
          tree.RadiusSearch(cloud.points[c], 3.0 * sigma[s + 1], idx, sq);
          const double v = sign * (Smooth(idx, sq, o.signal, sigma[s + 1]) - Smooth(idx, sq, o.signal, sigma[s]));
          if (v > best) {  // candidates ascend by index: ties keep the lowest
            best = v;
            located[i] = c;
          }
        }
        if (located[i] < 0) located[i] = o.index[i];
      }
    }
    for (int i = 0; i < m; ++i)
      if (located[i] >= 0) out.push_back(located[i]);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace voxfuse::recognition
