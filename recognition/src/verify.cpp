// Verification of a pose of the model in the scene: mean distance to the surface, fraction of the model on
// the surface and (volume scenes) in observed free space.
#include <voxfuse/recognition/detect.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace voxfuse::recognition {

double RotationDistanceDeg(const Pose& a, const Pose& b) {
  const Eigen::Matrix3d R = a.linear().transpose() * b.linear();
  const double c = std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

namespace {

// ScoreInstance on either a volume or a cloud's kd-tree.
Instance Score(const Volume* volume, const KdTree* scene_tree, const std::vector<Eigen::Vector3d>& model,
               const Pose& T_scene_model, const VerificationConfig& config) {
  Instance inst;
  inst.T_scene_model = T_scene_model;
  const long long n = static_cast<long long>(model.size());
  // Per-point values, summed serially afterwards so the result does not depend on the thread count.
  std::vector<double> dist(model.size(), -1.0);  // -1 = unobserved / no scene point close enough
  std::vector<char> free_space(model.size(), 0);
  const int threads = ThreadCount(config.num_threads);
  if (volume) {
    const double free_m = config.free_space_m > 0.0 ? config.free_space_m : 0.5 * volume->truncation_m();
#pragma omp parallel num_threads(threads)
    {
      SdfSampler sampler(*volume);
#pragma omp for schedule(static)
      for (long long i = 0; i < n; ++i) {
        const auto s = sampler.Sample(T_scene_model * model[i], config.min_weight);
        if (!s) continue;
        dist[i] = std::abs(static_cast<double>(s->sdf_m));
        free_space[i] = s->sdf_m > free_m;
      }
    }
  } else {
    Require(scene_tree != nullptr, "ScoreInstance: a cloud scene needs its kd-tree");
    const double max_d = config.cloud_max_distance_m;
    // Bounded nearest-neighbour searches (exact: the nearest scene point within the cut-off). Model points come
    // in chunks of neighbouring points; within a chunk each search is bounded by the distance to the previous
    // point's match too, which can only exclude points farther than some scene point, so the answer is unchanged.
    const long long chunk = 256;
    const long long chunks = (n + chunk - 1) / chunk;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
    for (long long c = 0; c < chunks; ++c) {
      int previous = -1;
      for (long long i = c * chunk; i < std::min(n, (c + 1) * chunk); ++i) {
        double d2 = 0.0;
        const int j = scene_tree->Nearest(T_scene_model * model[i], max_d, previous, &d2);
        if (j < 0) continue;
        previous = j;
        dist[i] = std::sqrt(d2);
      }
    }
  }
  double sum = 0.0;
  size_t valid = 0, near = 0;
  for (double d : dist) {
    if (d < 0.0) continue;
    sum += d;
    ++valid;
    if (d <= config.near_surface_m) ++near;
  }
  inst.score = valid ? sum / static_cast<double>(valid) : std::numeric_limits<double>::infinity();
  const size_t free_count = static_cast<size_t>(std::count(free_space.begin(), free_space.end(), 1));
  const double total = std::max<double>(1.0, static_cast<double>(model.size()));
  inst.surface_fraction = static_cast<double>(near) / total;
  inst.free_space_fraction = static_cast<double>(free_count) / total;
  inst.verified = near > 0 && inst.score <= config.max_score_m &&
                  inst.surface_fraction >= config.min_surface_fraction &&
                  inst.free_space_fraction <= config.max_free_space_fraction;
  return inst;
}

}  // namespace

Instance ScoreInstance(const DetectionScene& scene, const KdTree* scene_tree, const std::vector<Eigen::Vector3d>& model,
                       const Pose& T_scene_model, const VerificationConfig& config) {
  return Score(scene.volume, scene_tree, model, T_scene_model, config);
}

}  // namespace voxfuse::recognition
