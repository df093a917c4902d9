// Grouping diagnostics on the fused simulator engine: how many descriptor matches are true (the truly placed
// model keypoint lies within 2 voxels of the scene keypoint), how they spread over the consistency groups
// (EVAL_GROUPING=greedy for PCL's greedy grouping), how many of their pairs agree, and their descriptor ranks.
//   diag_grouping_sim [seeds=4,9] [voxel_m=0.005] [detector=sift]
#include "engine_fixture.hpp"  // test/recognition: the fused engines and the triplet model

#include <voxfuse/core/kdtree.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

namespace vr = voxfuse::recognition;
using namespace voxfuse;

int main(int argc, char** argv) {
  std::vector<int> seeds;
  std::stringstream seed_list(argc > 1 ? argv[1] : "4,9");
  for (std::string v; std::getline(seed_list, v, ',');) seeds.push_back(std::atoi(v.c_str()));
  const double voxel = argc > 2 ? std::atof(argv[2]) : 0.005;
  const auto method = vr::ParseKeypointMethod(argc > 3 ? argv[3] : "sift");
  const PointCloud model = test::TripletModel(voxel);
  auto config = test::EngineDetectConfig(method, voxel);
  if (const char* g = std::getenv("EVAL_GROUPING"); g && std::string(g) == "greedy")
    config.grouping.strategy = vr::GroupingStrategy::kGreedy;
  for (int seed : seeds) {
    const auto engine = test::FuseEngine(static_cast<std::uint32_t>(seed), voxel);
    SurfacePointsConfig sp;
    sp.min_weight = config.verification.min_weight;
    const PointCloud scene = ExtractSurfacePoints(*engine.volume, sp);
    const KdTree scene_tree(scene.points), model_tree(model.points);
    const auto skp = vr::Gather(scene.points, vr::DetectKeypoints(scene, config.scene_keypoints));
    const auto mkp = vr::Gather(model.points, vr::DetectKeypoints(model, config.model_keypoints));
    const auto scene_shot = vr::ComputeShot(scene, scene_tree, skp, config.shot);
    const auto model_shot = vr::ComputeShot(model, model_tree, mkp, config.shot);
    const vr::DescriptorView mv{model_shot.descriptors.front().data(), model_shot.descriptors.size(), vr::kShotSize};
    const vr::DescriptorView sv{scene_shot.descriptors.front().data(), scene_shot.descriptors.size(), vr::kShotSize};
    const auto corr = vr::MatchDescriptors(mv, sv, config.match);
    const Pose T = engine.T_world_part;
    auto is_true = [&](const vr::Correspondence& c) {
      return (T * mkp[c.model_index] - skp[c.scene_index]).norm() <= 2.0 * voxel;
    };
    std::vector<size_t> truth;
    for (size_t i = 0; i < corr.size(); ++i)
      if (is_true(corr[i])) truth.push_back(i);
    // Scene keypoints on the part (a model point within 1.5 voxels after the true pose).
    size_t on_part = 0;
    for (const auto& p : skp) {
      double d2 = 0;
      model_tree.Nearest(T.inverse() * p, &d2);
      on_part += d2 <= 2.25 * voxel * voxel;
    }
    const auto groups = vr::GroupGeometricConsistency(mkp, skp, corr, config.grouping);
    std::printf("seed %d %s: scene kp %zu (%zu on part), model kp %zu, matches %zu, true %zu, groups %zu\n", seed,
                vr::ToString(method).c_str(), skp.size(), on_part, mkp.size(), corr.size(), truth.size(),
                groups.size());
    std::vector<char> in_truth(corr.size(), 0);
    for (size_t t : truth) in_truth[t] = 1;
    for (size_t g = 0; g < groups.size(); ++g) {
      size_t nt = 0;
      for (size_t m : groups[g].members) nt += in_truth[m];
      if (nt) std::printf("  group %zu: %zu members, %zu true\n", g, groups[g].members.size(), nt);
    }
    // Pairwise consistency among the true matches (distinct model and scene keypoints).
    size_t consistent_pairs = 0, pairs = 0;
    for (size_t a = 0; a < truth.size(); ++a)
      for (size_t b = a + 1; b < truth.size(); ++b) {
        const auto &ca = corr[truth[a]], &cb = corr[truth[b]];
        if (ca.model_index == cb.model_index || ca.scene_index == cb.scene_index) continue;
        ++pairs;
        const double dm = (mkp[ca.model_index] - mkp[cb.model_index]).norm();
        const double ds = (skp[ca.scene_index] - skp[cb.scene_index]).norm();
        consistent_pairs += std::abs(dm - ds) < config.grouping.consensus_epsilon_m;
      }
    std::printf("  true pairs consistent %zu / %zu; distinct scene kp among true %zu\n", consistent_pairs, pairs, [&] {
      std::vector<size_t> s;
      for (size_t t : truth) s.push_back(corr[t].scene_index);
      std::sort(s.begin(), s.end());
      return static_cast<size_t>(std::unique(s.begin(), s.end()) - s.begin());
    }());
    for (size_t t : truth)
      std::printf("  true match m%zu s%zu d2 %.3f rank-by-distance %zu\n", corr[t].model_index, corr[t].scene_index,
                  corr[t].squared_distance,
                  static_cast<size_t>(std::count_if(corr.begin(), corr.end(), [&](const vr::Correspondence& c) {
                    return c.squared_distance < corr[t].squared_distance;
                  })));
  }
  return 0;
}
