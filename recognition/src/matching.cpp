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

using Neighbour = DescriptorKdTree::Neighbour;

struct Node {
  // Inner node: split dimension and value, children indices. Leaf: [begin, end) into the reordered rows.
  int split_dim = -1;  // -1 marks a leaf
  float split_value = 0.0f;
  unsigned left = 0, right = 0;
  unsigned begin = 0, end = 0;
};

}  // namespace

struct DescriptorKdTree::Impl {
  size_t dim = 0;
  size_t leaf_size = 12;
  std::vector<float> rows;        // valid descriptors, reordered so each leaf is contiguous
  std::vector<size_t> original;   // original row index of each reordered row
  std::vector<Node> nodes;

  unsigned Build(std::vector<size_t>& idx, const DescriptorView& view, unsigned begin, unsigned end) {
    const unsigned id = static_cast<unsigned>(nodes.size());
    nodes.emplace_back();
    if (end - begin <= leaf_size) {
      nodes[id].begin = begin;
      nodes[id].end = end;
      return id;
    }
    // Split the widest dimension (largest max - min) at its median.
    int best_dim = 0;
    float best_spread = -1.0f;
    for (size_t d = 0; d < dim; ++d) {
      float lo = std::numeric_limits<float>::max(), hi = -lo;
      for (unsigned i = begin; i < end; ++i) {
        const float v = view.Row(idx[i])[d];
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      if (hi - lo > best_spread) {
        best_spread = hi - lo;
        best_dim = static_cast<int>(d);
      }
    }
    if (best_spread <= 0.0f) {  // all identical: a leaf, however large
      nodes[id].begin = begin;
      nodes[id].end = end;
      return id;
    }
    const unsigned mid = begin + (end - begin) / 2;
    auto less = [&](size_t a, size_t b) {
      const float va = view.Row(a)[best_dim], vb = view.Row(b)[best_dim];
      return va < vb || (va == vb && a < b);
    };
    std::nth_element(idx.begin() + begin, idx.begin() + mid, idx.begin() + end, less);
    const float split = view.Row(idx[mid])[best_dim];
    nodes[id].split_dim = best_dim;
    nodes[id].split_value = split;
    const unsigned l = Build(idx, view, begin, mid);
    const unsigned r = Build(idx, view, mid, end);
    nodes[id].left = l;
    nodes[id].right = r;
    return id;
  }

  // Exact search: `offsets` holds the per-dimension distance from the query to the current cell
  // (non-zero only along split dimensions crossed so far), `cell_d2` their squared sum.
  void Search(unsigned node_id, const float* q, std::vector<float>& offsets, float cell_d2,
              Neighbour& best) const {
    const Node& node = nodes[node_id];
    if (node.split_dim < 0) {
      for (unsigned i = node.begin; i < node.end; ++i) {
        const float* row = &rows[static_cast<size_t>(i) * dim];
        float d2 = 0.0f;
        size_t d = 0;
        // Partial distance with early exit every 16 dimensions once it exceeds the best.
        for (; d < dim; d += 16) {
          const size_t stop = std::min(dim, d + 16);
          for (size_t k = d; k < stop; ++k) {
            const float diff = row[k] - q[k];
            d2 += diff * diff;
          }
          if (d2 > best.squared_distance) break;
        }
        if (d2 < best.squared_distance || (d2 == best.squared_distance && original[i] < best.index)) {
          best.squared_distance = d2;
          best.index = original[i];
        }
      }
      return;
    }
    const int sd = node.split_dim;
    const float diff = q[sd] - node.split_value;
    const unsigned near = diff < 0.0f ? node.left : node.right;
    const unsigned far = diff < 0.0f ? node.right : node.left;
    Search(near, q, offsets, cell_d2, best);
    const float old = offsets[sd];
    const float far_d2 = cell_d2 - old * old + diff * diff;
    if (far_d2 <= best.squared_distance) {
      offsets[sd] = diff;
      Search(far, q, offsets, far_d2, best);
      offsets[sd] = old;
    }
  }
};

DescriptorKdTree::DescriptorKdTree(const DescriptorView& view, size_t leaf_size) : impl_(new Impl) {
  Require(view.dim > 0, "DescriptorKdTree: descriptor dimension must be positive");
  Require(view.count == 0 || view.data != nullptr, "DescriptorKdTree: null descriptor data");
  impl_->dim = view.dim;
  impl_->leaf_size = std::max<size_t>(1, leaf_size);
  std::vector<size_t> idx;
  idx.reserve(view.count);
  for (size_t i = 0; i < view.count; ++i)
    if (IsValid(view.Row(i), view.dim)) idx.push_back(i);
  if (idx.empty()) return;
  impl_->Build(idx, view, 0, static_cast<unsigned>(idx.size()));
  impl_->rows.resize(idx.size() * view.dim);
  impl_->original = idx;
  for (size_t i = 0; i < idx.size(); ++i)
    std::copy(view.Row(idx[i]), view.Row(idx[i]) + view.dim, impl_->rows.begin() + i * view.dim);
}

DescriptorKdTree::~DescriptorKdTree() = default;
DescriptorKdTree::DescriptorKdTree(DescriptorKdTree&&) noexcept = default;
DescriptorKdTree& DescriptorKdTree::operator=(DescriptorKdTree&&) noexcept = default;

size_t DescriptorKdTree::size() const { return impl_->original.size(); }
size_t DescriptorKdTree::dim() const { return impl_->dim; }

DescriptorKdTree::Neighbour DescriptorKdTree::Nearest(const float* query) const {
  Neighbour best;
  best.index = std::numeric_limits<size_t>::max();
  best.squared_distance = std::numeric_limits<float>::infinity();
  if (impl_->nodes.empty()) return best;
  std::vector<float> offsets(impl_->dim, 0.0f);
  impl_->Search(0, query, offsets, 0.0f, best);
  return best;
}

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
    for (size_t r = begin; r < end; ++r) Q.row(r - begin) = Eigen::Map<const Eigen::VectorXf>(scene.Row(r), dim).transpose();
    const Eigen::MatrixXf dots = M * Q.transpose();  // model x queries (single-threaded inside this loop)
    for (size_t r = begin; r < end; ++r) {
      const float* q = scene.Row(r);
      if (!IsValid(q, dim)) continue;
      const float q2 = Q.row(r - begin).squaredNorm();
      const auto col = dots.col(static_cast<Eigen::Index>(r - begin));
      float approx_min = std::numeric_limits<float>::infinity();
      for (Eigen::Index m = 0; m < col.size(); ++m) approx_min = std::min(approx_min, model_norm2[m] + q2 - 2.0f * col[m]);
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
