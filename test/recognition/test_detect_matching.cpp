// Descriptor matching against a brute-force oracle; grouping and RANSAC against known rigid transforms.
#include <voxfuse/recognition/grouping.hpp>
#include <voxfuse/recognition/matching.hpp>
#include <voxfuse/recognition/pose_estimation.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace vr = voxfuse::recognition;
using voxfuse::Pose;

namespace {

// Sparse, non-negative, unit-norm rows like SHOT histograms (most bins empty).
std::vector<float> RandomDescriptors(size_t count, size_t dim, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> d(count * dim, 0.0f);
  for (size_t i = 0; i < count; ++i) {
    double norm = 0.0;
    for (size_t k = 0; k < dim; ++k) {
      if (u(rng) < 0.2f) d[i * dim + k] = u(rng);
      norm += d[i * dim + k] * d[i * dim + k];
    }
    if (norm > 0)
      for (size_t k = 0; k < dim; ++k) d[i * dim + k] /= static_cast<float>(std::sqrt(norm));
  }
  return d;
}

Pose MakePose(double ax, double ay, double az, const Eigen::Vector3d& t) {
  Pose T = Pose::Identity();
  T.linear() = (Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(ax, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = t;
  return T;
}

double RotationErrorDeg(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / M_PI;
}

}  // namespace

TEST(MatchDescriptors, ThresholdInvalidAndThreadIndependence) {
  std::mt19937 rng(3);
  const size_t dim = 352, n = 300;
  auto model = RandomDescriptors(n, dim, rng);
  // Scene: noisy copies of the first 100 model descriptors (scene i <-> model i) + 100 unrelated ones.
  auto scene = RandomDescriptors(200, dim, rng);
  std::normal_distribution<float> noise(0.0f, 0.005f);
  for (size_t i = 0; i < 100; ++i)
    for (size_t k = 0; k < dim; ++k) scene[i * dim + k] = model[i * dim + k] + noise(rng);
  scene[5 * dim] = std::numeric_limits<float>::quiet_NaN();  // invalid descriptor never matches
  model[7 * dim] = std::numeric_limits<float>::quiet_NaN();  // nor does an invalid model one
  vr::MatchConfig config;
  config.max_squared_distance = 0.25f;
  config.num_threads = 1;
  const auto serial = vr::MatchDescriptors({model.data(), n, dim}, {scene.data(), 200, dim}, config);
  config.num_threads = 4;
  const auto parallel = vr::MatchDescriptors({model.data(), n, dim}, {scene.data(), 200, dim}, config);
  ASSERT_EQ(serial.size(), parallel.size());
  for (size_t i = 0; i < serial.size(); ++i) {
    EXPECT_EQ(serial[i].scene_index, parallel[i].scene_index);
    EXPECT_EQ(serial[i].model_index, parallel[i].model_index);
  }
  size_t true_matches = 0;
  for (const auto& c : serial) {
    EXPECT_LT(c.squared_distance, 0.25f);
    EXPECT_NE(c.scene_index, 5u);
    EXPECT_NE(c.model_index, 7u);
    if (c.scene_index < 100) {
      EXPECT_EQ(c.model_index, c.scene_index);
      ++true_matches;
    }
  }
  // Noise of 0.005 per bin gives squared distance ~352 * 2.5e-5 = 0.009 << 0.25: all 98 valid copies match
  // (100 minus scene 5 and model 7).
  EXPECT_EQ(true_matches, 98u);
  // Unrelated random unit descriptors with 20% occupancy lie ~1.6 apart in squared distance: none passes.
  EXPECT_EQ(serial.size(), 98u);
}

// max_matches_per_scene = k: per scene descriptor, the k nearest valid model descriptors under the threshold,
// nearest first, against a brute-force oracle; thread count does not change the answer.
TEST(MatchDescriptors, KNearestEqualBruteForce) {
  std::mt19937 rng(5);
  const size_t dim = 352, n = 200, m = 60;
  const auto model = RandomDescriptors(n, dim, rng);
  const auto scene = RandomDescriptors(m, dim, rng);
  vr::MatchConfig config;
  config.max_squared_distance = 1.9f;  // random rows lie ~1.6 apart: most but not all pass
  config.max_matches_per_scene = 4;
  config.num_threads = 1;
  const auto serial = vr::MatchDescriptors({model.data(), n, dim}, {scene.data(), m, dim}, config);
  config.num_threads = 3;
  const auto parallel = vr::MatchDescriptors({model.data(), n, dim}, {scene.data(), m, dim}, config);
  std::vector<vr::Correspondence> oracle;
  for (size_t s = 0; s < m; ++s) {
    std::vector<std::pair<float, size_t>> d;
    for (size_t i = 0; i < n; ++i) {
      float d2 = 0.0f;
      for (size_t k = 0; k < dim; ++k)
        d2 += (model[i * dim + k] - scene[s * dim + k]) * (model[i * dim + k] - scene[s * dim + k]);
      if (d2 < config.max_squared_distance) d.push_back({d2, i});
    }
    std::sort(d.begin(), d.end());
    for (size_t r = 0; r < d.size() && r < 4; ++r) oracle.push_back({d[r].second, s, d[r].first});
  }
  ASSERT_EQ(serial.size(), oracle.size());
  ASSERT_EQ(parallel.size(), oracle.size());
  for (size_t i = 0; i < oracle.size(); ++i) {
    EXPECT_EQ(serial[i].scene_index, oracle[i].scene_index);
    EXPECT_EQ(serial[i].model_index, oracle[i].model_index);
    EXPECT_NEAR(serial[i].squared_distance, oracle[i].squared_distance, 1e-4f);  // float summation order
    EXPECT_EQ(parallel[i].model_index, serial[i].model_index);
  }
}

TEST(FitRigidTransform, RecoversExactTransformAndRejectsCollinear) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Pose T = MakePose(0.3, -1.2, 2.5, {0.4, -2.0, 1.1});
  std::vector<Eigen::Vector3d> src, dst;
  for (int i = 0; i < 20; ++i) {
    src.emplace_back(u(rng), u(rng), u(rng));
    dst.push_back(T * src.back());
  }
  const auto fit = vr::FitRigidTransform(src, dst);
  ASSERT_TRUE(fit);
  EXPECT_LT((fit->matrix() - T.matrix()).cwiseAbs().maxCoeff(), 1e-9);  // exact data: round-off only
  EXPECT_NEAR(fit->linear().determinant(), 1.0, 1e-12);
  const std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}};
  EXPECT_FALSE(vr::FitRigidTransform(line, line));
  EXPECT_FALSE(vr::FitRigidTransform({src[0], src[1]}, {dst[0], dst[1]}));
}

class RansacGrouping : public ::testing::TestWithParam<int> {};

// Two instances of a model in a scene plus 40% random outliers: grouping separates them and RANSAC finds
// both poses.
TEST_P(RansacGrouping, FindsBothInstancesAmongOutliers) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  std::normal_distribution<double> noise(0.0, 0.001);
  std::vector<Eigen::Vector3d> model(60);
  for (auto& p : model) p = {u(rng), u(rng), u(rng)};
  const Pose T1 = MakePose(0.2, 0.1, 1.0, {1.0, 0.0, 0.5});
  const Pose T2 = MakePose(-0.4, 0.3, -2.0, {-1.0, 0.7, 0.2});
  std::vector<Eigen::Vector3d> scene;
  std::vector<vr::Correspondence> corr;
  for (size_t i = 0; i < 40; ++i) {
    corr.push_back({i, scene.size(), 0.01f * (i % 7)});
    scene.push_back(T1 * model[i] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  }
  for (size_t i = 20; i < 50; ++i) {
    corr.push_back({i, scene.size(), 0.02f + 0.01f * (i % 5)});
    scene.push_back(T2 * model[i] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  }
  std::uniform_int_distribution<size_t> pick(0, model.size() - 1);
  for (int i = 0; i < 45; ++i) {  // outliers: random model index, random scene position near instance 1
    corr.push_back({pick(rng), scene.size(), 0.05f});
    scene.push_back(T1.translation() + Eigen::Vector3d(u(rng), u(rng), u(rng)) * 3.0);
  }
  vr::GroupingConfig gc;
  gc.consensus_epsilon_m = 0.006;  // 6 x the noise sigma: true pairs differ by < 2*sqrt(2)*sigma*~2
  gc.min_group_size = 8;
  gc.num_threads = GetParam();
  const auto groups = vr::GroupGeometricConsistency(model, scene, corr, gc);
  ASSERT_GE(groups.size(), 2u);

  vr::RansacConfig rc;
  rc.inlier_threshold_m = 0.005;  // 5 sigma of the 3D noise norm
  rc.max_iterations = 500;
  rc.seed = 42;
  rc.num_threads = GetParam();
  int found1 = 0, found2 = 0;
  for (const auto& g : groups) {
    const auto r = vr::EstimatePoseRansac(model, scene, corr, rc, g.members);
    if (!r.success) continue;
    const Pose* truth = r.inliers.size() && corr[r.inliers[0]].scene_index < 40 ? &T1 : &T2;
    const double terr = (r.T_scene_model.translation() - truth->translation()).norm();
    const double rerr = RotationErrorDeg(r.T_scene_model, *truth);
    // 1 mm noise over 0.2 m-wide sets of >= 8 points: a few mm and a few tenths of a degree at most.
    if (terr < 0.005 && rerr < 1.0) (truth == &T1 ? found1 : found2)++;
  }
  EXPECT_GE(found1, 1);
  EXPECT_GE(found2, 1);

  // RANSAC over everything finds the larger instance (40 vs 30 correspondences), independent of threads.
  rc.max_iterations = 2000;
  const auto all = vr::EstimatePoseRansac(model, scene, corr, rc);
  ASSERT_TRUE(all.success);
  EXPECT_LT((all.T_scene_model.translation() - T1.translation()).norm(), 0.003);
  EXPECT_LT(RotationErrorDeg(all.T_scene_model, T1), 0.5);
  EXPECT_GE(all.inliers.size(), 38u);  // 40 true minus at most a couple of noise tails beyond 5 sigma
  rc.num_threads = 1;
  const auto serial = vr::EstimatePoseRansac(model, scene, corr, rc);
  EXPECT_EQ(serial.inliers, all.inliers);
  EXPECT_TRUE(serial.T_scene_model.isApprox(all.T_scene_model, 0.0));
}

// Six exact matches of one instance plus a wrong match with a smaller descriptor distance whose scene point is
// the true one mirrored through the plane of three of them: it agrees with those three (a mirror keeps
// distances to points on it) and with none of the other three. Greedy grouping seeds with the wrong match,
// takes the three it agrees with and strands the rest; consensus grouping keeps all six true matches together.
TEST(GroupGeometricConsistency, ConsensusKeepsTrueMatchesAWrongSeedSplitsInGreedy) {
  const Pose T = MakePose(0.3, -0.2, 0.8, {0.5, 0.1, 1.0});
  const std::vector<Eigen::Vector3d> model = {{0, 0, 0},          {0.1, 0, 0},         {0, 0.1, 0},
                                              {0.02, 0.03, 0.08}, {0.09, 0.07, -0.06}, {-0.05, 0.08, 0.05},
                                              {0.04, 0.02, 0.05}};
  std::vector<Eigen::Vector3d> scene;
  for (size_t i = 0; i < 6; ++i) scene.push_back(T * model[i]);
  // Mirror of the wrong match's true position through the scene plane of matches 0-2.
  const Eigen::Vector3d n = (scene[1] - scene[0]).cross(scene[2] - scene[0]).normalized();
  const Eigen::Vector3d p = T * model[6];
  scene.push_back(p - 2.0 * n.dot(p - scene[0]) * n);
  std::vector<vr::Correspondence> corr;
  for (size_t i = 0; i < 6; ++i) corr.push_back({i, i, 0.1f + 0.01f * static_cast<float>(i)});
  corr.push_back({6, 6, 0.05f});  // the wrong match comes first in descriptor order
  vr::GroupingConfig gc;
  gc.consensus_epsilon_m = 0.002;
  gc.min_group_size = 4;
  gc.strategy = vr::GroupingStrategy::kGreedy;
  const auto greedy = vr::GroupGeometricConsistency(model, scene, corr, gc);
  ASSERT_EQ(greedy.size(), 1u);  // {wrong, 0, 1, 2}; {3, 4, 5} is too small
  EXPECT_EQ(greedy[0].members.front(), 6u);
  EXPECT_EQ(greedy[0].members.size(), 4u);
  gc.strategy = vr::GroupingStrategy::kConsensus;
  for (int threads : {1, 2}) {
    gc.num_threads = threads;
    const auto consensus = vr::GroupGeometricConsistency(model, scene, corr, gc);
    ASSERT_FALSE(consensus.empty());
    std::vector<size_t> best = consensus.front().members;  // largest group first
    std::sort(best.begin(), best.end());
    EXPECT_EQ(best, (std::vector<size_t>{0, 1, 2, 3, 4, 5})) << threads << " threads";
    // The mixed group seeded by the wrong match is still there, once.
    EXPECT_EQ(std::count_if(consensus.begin(), consensus.end(),
                            [](const vr::CorrespondenceGroup& g) {
                              return std::find(g.members.begin(), g.members.end(), size_t{6}) != g.members.end();
                            }),
              1)
        << threads << " threads";
  }
  // Only the best max_consensus_matches take part: the true match with the largest distance (5) drops out.
  gc.max_consensus_matches = 6;
  const auto capped = vr::GroupGeometricConsistency(model, scene, corr, gc);
  ASSERT_FALSE(capped.empty());
  for (const auto& g : capped) EXPECT_EQ(std::count(g.members.begin(), g.members.end(), size_t{5}), 0);
  EXPECT_EQ(capped.front().members.size(), 5u);
}

INSTANTIATE_TEST_SUITE_P(Threads, RansacGrouping, ::testing::Values(1, 3));
