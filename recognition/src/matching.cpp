#include <voxfuse/recognition/matching.hpp>
#include <voxfuse/core/parallel.hpp>

#include <voxfuse/core/error.hpp>

#include <Eigen/Core>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace voxfuse::recognition {

namespace {

bool IsValid(const float* row, size_t dim) {
  for (size_t d = 0; d < dim; ++d)
    if (!std::isfinite(row[d])) return false;
  return true;
}

// The nearest model descriptor found so far for one scene descriptor.
struct Neighbour {
  size_t index = 0;  // model row
  float squared_distance = 0.0f;
};

}  // namespace

std::vector<Correspondence> MatchDescriptors(const DescriptorView& model, const DescriptorView& scene,
                                             const MatchConfig& config) {
  if (model.count == 0 || scene.count == 0) return {};
  Require(model.dim == scene.dim, "MatchDescriptors: model and scene descriptors differ in dimension");
  Require(model.data != nullptr && scene.data != nullptr, "MatchDescriptors: null descriptor data");
  const int threads = ThreadCount(config.num_threads);
  const size_t dim = model.dim;
  // In 352 dimensions a k-d tree prunes little, so the search is exhaustive and blocked: |a - b|^2 =
  // |a|^2 + |b|^2 - 2 a.b with the dot products from one matrix product per block of scene rows; candidates
  // within a rounding margin of the block minimum are then re-scored exactly, so the result equals a plain
  // brute-force search (ties to the lower model index) and does not depend on the thread count.
  std::vector<size_t> valid_model;
  for (size_t i = 0; i < model.count; ++i)
    if (IsValid(model.Row(i), dim)) valid_model.push_back(i);
  if (valid_model.empty()) return {};
  using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  RowMatrix M(valid_model.size(), dim);
  for (size_t r = 0; r < valid_model.size(); ++r)
    M.row(r) = Eigen::Map<const Eigen::VectorXf>(model.Row(valid_model[r]), dim).transpose();
  const Eigen::VectorXf model_norm2 = M.rowwise().squaredNorm();
  const float margin = 1e-4f;

  std::vector<Correspondence> per_scene(scene.count);
  const size_t k_extra = static_cast<size_t>(std::max(1, config.max_matches_per_scene) - 1);
  std::vector<std::vector<Correspondence>> extra(k_extra > 0 ? scene.count : 0);
  std::vector<char> keep(scene.count, 0);
  const long long block = 64;
  const long long blocks = (static_cast<long long>(scene.count) + block - 1) / block;
#pragma omp parallel num_threads(threads)
  {
    // Eigen parallelises a product outside an active parallel region with omp_get_max_threads() threads; this
    // thread's own ICV set to 1 keeps each block's product on its thread (a nested team per block of a 1-thread
    // run costs more than the product itself).
    omp_set_num_threads(1);
#pragma omp for schedule(dynamic, 1)
    for (long long b = 0; b < blocks; ++b) {
      const size_t begin = static_cast<size_t>(b * block);
      const size_t end = std::min(scene.count, begin + static_cast<size_t>(block));
      RowMatrix Q(end - begin, dim);
      for (size_t r = begin; r < end; ++r)
        Q.row(r - begin) = Eigen::Map<const Eigen::VectorXf>(scene.Row(r), dim).transpose();
      const Eigen::MatrixXf dots = M * Q.transpose();  // model x queries (single-threaded inside this loop)
      for (size_t r = begin; r < end; ++r) {
        const float* q = scene.Row(r);
        if (!IsValid(q, dim)) continue;
        const float q2 = Q.row(r - begin).squaredNorm();
        const auto col = dots.col(static_cast<Eigen::Index>(r - begin));
        float approx_min = std::numeric_limits<float>::infinity();
        for (Eigen::Index m = 0; m < col.size(); ++m)
          approx_min = std::min(approx_min, model_norm2[m] + q2 - 2.0f * col[m]);
        Neighbour best_nn{std::numeric_limits<size_t>::max(), std::numeric_limits<float>::infinity()};
        for (Eigen::Index m = 0; m < col.size(); ++m) {
          if (model_norm2[m] + q2 - 2.0f * col[m] > approx_min + margin) continue;
          const float* row = model.Row(valid_model[m]);
          float d2 = 0.0f;
          for (size_t k = 0; k < dim; ++k) {
            const float diff = row[k] - q[k];
            d2 += diff * diff;
          }
          if (d2 < best_nn.squared_distance) best_nn = {valid_model[m], d2};  // ascending m: ties keep lower index
        }
        if (best_nn.squared_distance < config.max_squared_distance) {
          per_scene[r] = {best_nn.index, r, best_nn.squared_distance};
          keep[r] = 1;
        }
        if (k_extra > 0 && keep[r]) {
          // The next k_extra nearest: exact re-score of every candidate within the margin of the k-th approximate
          // distance, sorted by (distance, model index).
          std::vector<std::pair<float, Eigen::Index>> approx;
          for (Eigen::Index m = 0; m < col.size(); ++m) {
            const float a = model_norm2[m] + q2 - 2.0f * col[m];
            if (a < config.max_squared_distance + margin) approx.push_back({a, m});
          }
          const size_t want = std::min(approx.size(), k_extra + 1);
          if (want == 0) continue;
          std::nth_element(approx.begin(), approx.begin() + (want - 1), approx.end());
          const float bound = approx[want - 1].first + margin;
          std::vector<std::pair<float, size_t>> exact;
          for (const auto& [a, m] : approx) {
            if (a > bound) continue;
            const float* row = model.Row(valid_model[m]);
            float d2 = 0.0f;
            for (size_t k = 0; k < dim; ++k) {
              const float diff = row[k] - q[k];
              d2 += diff * diff;
            }
            if (d2 < config.max_squared_distance) exact.push_back({d2, valid_model[m]});
          }
          std::sort(exact.begin(), exact.end());
          for (size_t e = 1; e < exact.size() && e <= k_extra; ++e)  // exact[0] is best_nn
            extra[r].push_back({exact[e].second, r, exact[e].first});
        }
      }
    }
  }
  std::vector<Correspondence> out;
  for (size_t s = 0; s < scene.count; ++s) {
    if (!keep[s]) continue;
    out.push_back(per_scene[s]);
    if (k_extra > 0) out.insert(out.end(), extra[s].begin(), extra[s].end());
  }
  return out;
}

}  // namespace voxfuse::recognition
