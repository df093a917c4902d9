#include <voxfuse/recognition/grouping.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <set>

namespace voxfuse::recognition {

namespace {

// Pairwise rigid consistency of two correspondences (distinct keypoints on both sides).
struct PairCheck {
  const std::vector<Eigen::Vector3d>& model;
  const std::vector<Eigen::Vector3d>& scene;
  const std::vector<Correspondence>& corr;
  double eps, min_pair2;

  bool operator()(size_t a, size_t b) const {
    const auto& ca = corr[a];
    const auto& cb = corr[b];
    if (ca.model_index == cb.model_index || ca.scene_index == cb.scene_index) return false;
    const double dm2 = (model[ca.model_index] - model[cb.model_index]).squaredNorm();
    if (dm2 < min_pair2) return true;
    return std::abs(std::sqrt(dm2) - (scene[ca.scene_index] - scene[cb.scene_index]).norm()) < eps;
  }
};

std::vector<CorrespondenceGroup> GreedyGroups(const PairCheck& consistent, const std::vector<size_t>& order,
                                              size_t min_size) {
  const size_t n = order.size();
  std::vector<char> used(n, 0);
  std::vector<CorrespondenceGroup> groups;
  std::vector<size_t> members;
  for (size_t oi = 0; oi < n; ++oi) {
    const size_t seed = order[oi];
    if (used[seed]) continue;
    members.assign(1, seed);
    for (size_t oj = 0; oj < n; ++oj) {
      const size_t cand = order[oj];
      if (cand == seed || used[cand]) continue;
      if (std::all_of(members.begin(), members.end(), [&](size_t k) { return consistent(k, cand); }))
        members.push_back(cand);
    }
    if (members.size() >= min_size) {
      for (size_t k : members) used[k] = 1;
      groups.push_back({members});
    }
  }
  return groups;
}

// Pairwise consistency of the matches order[0..n) as n rows of n bits (row p, bit q: order[p] and order[q]
// agree), filled in parallel. n^2 / 8 bytes: 50 MB for 20k matches.
class ConsistencyBits {
 public:
  ConsistencyBits(const PairCheck& consistent, const std::vector<size_t>& order, int threads)
      : words_((order.size() + 63) / 64), bits_(order.size() * words_, 0) {
    const long long rows = static_cast<long long>(order.size());
#pragma omp parallel for num_threads(threads) schedule(dynamic, 16)
    for (long long p = 0; p < rows; ++p)
      for (size_t q = 0; q < order.size(); ++q)
        if (static_cast<size_t>(p) != q && consistent(order[p], order[q]))
          bits_[static_cast<size_t>(p) * words_ + q / 64] |= std::uint64_t{1} << (q % 64);
  }
  bool Agree(size_t p, size_t q) const { return (Row(p)[q / 64] >> (q % 64)) & 1u; }
  // Matches agreeing with both p and q.
  int CommonCount(size_t p, size_t q) const {
    int count = 0;
    for (size_t w = 0; w < words_; ++w) count += __builtin_popcountll(Row(p)[w] & Row(q)[w]);
    return count;
  }

 private:
  const std::uint64_t* Row(size_t p) const { return bits_.data() + p * words_; }
  size_t words_;
  std::vector<std::uint64_t> bits_;
};

std::vector<CorrespondenceGroup> ConsensusGroups(const PairCheck& consistent, const std::vector<size_t>& order,
                                                 size_t min_size, int num_threads) {
  const int threads = ThreadCount(num_threads);
  const ConsistencyBits agree(consistent, order, threads);
  const size_t n = order.size();
  std::vector<std::vector<size_t>> grown(n);
#pragma omp parallel for num_threads(threads) schedule(dynamic, 8)
  for (long long seed = 0; seed < static_cast<long long>(n); ++seed) {
    // Positions in descriptor order throughout; mapped to correspondence indices when kept.
    std::vector<size_t> cand;  // consistent with the seed
    for (size_t q = 0; q < n; ++q)
      if (agree.Agree(seed, q)) cand.push_back(q);
    if (cand.size() + 1 < min_size) continue;
    // How many of the seed's other candidates each one agrees with: true matches agree with each other, wrong
    // ones only by chance, so taking the best-connected first keeps a wrong early match from blocking the true.
    std::vector<int> degree(cand.size());
    for (size_t a = 0; a < cand.size(); ++a) degree[a] = agree.CommonCount(seed, cand[a]);
    std::vector<size_t> by_degree(cand.size());
    std::iota(by_degree.begin(), by_degree.end(), size_t{0});
    std::stable_sort(by_degree.begin(), by_degree.end(), [&](size_t a, size_t b) { return degree[a] > degree[b]; });
    std::vector<size_t> members{static_cast<size_t>(seed)};
    for (size_t k : by_degree) {
      if (static_cast<size_t>(degree[k]) + 2 < min_size) break;  // too few partners to be in a group of min_size
      if (std::all_of(members.begin() + 1, members.end(), [&](size_t m) { return agree.Agree(m, cand[k]); }))
        members.push_back(cand[k]);
    }
    if (members.size() < min_size) continue;
    for (auto& m : members) m = order[m];
    grown[seed] = std::move(members);
  }
  // Keep each distinct member set once (first seed), largest groups first.
  std::set<std::vector<size_t>> seen;
  std::vector<CorrespondenceGroup> groups;
  for (auto& g : grown) {
    if (g.empty()) continue;
    std::vector<size_t> key = g;
    std::sort(key.begin(), key.end());
    if (seen.insert(std::move(key)).second) groups.push_back({std::move(g)});
  }
  std::stable_sort(groups.begin(), groups.end(), [](const CorrespondenceGroup& a, const CorrespondenceGroup& b) {
    return a.members.size() > b.members.size();
  });
  return groups;
}

}  // namespace

std::vector<CorrespondenceGroup> GroupGeometricConsistency(const std::vector<Eigen::Vector3d>& model_points,
                                                           const std::vector<Eigen::Vector3d>& scene_points,
                                                           const std::vector<Correspondence>& correspondences,
                                                           const GroupingConfig& config) {
  Require(config.consensus_epsilon_m > 0.0, "GroupGeometricConsistency: consensus_epsilon_m must be positive");
  for (const auto& c : correspondences)
    Require(c.model_index < model_points.size() && c.scene_index < scene_points.size(),
            "GroupGeometricConsistency: correspondence index out of range");
  std::vector<size_t> order(correspondences.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return correspondences[a].squared_distance < correspondences[b].squared_distance;
  });
  const PairCheck consistent{model_points, scene_points, correspondences, config.consensus_epsilon_m,
                             config.min_pair_distance_m * config.min_pair_distance_m};
  const size_t min_size = std::max<size_t>(1, config.min_group_size);
  if (config.strategy == GroupingStrategy::kGreedy) return GreedyGroups(consistent, order, min_size);
  if (config.max_consensus_matches > 0 && order.size() > config.max_consensus_matches)
    order.resize(config.max_consensus_matches);
  return ConsensusGroups(consistent, order, min_size, config.num_threads);
}

}  // namespace voxfuse::recognition
