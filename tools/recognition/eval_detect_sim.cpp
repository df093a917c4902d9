// Accuracy table of the filter-triplet detection in fused simulator engines: for each keypoint detector and
// seed, the translation / rotation error of the best instance against the ground truth, and the run time.
//   eval_detect_sim [num_seeds=10] [voxel_m=0.005] [detectors=uniform,iss,harris,sift] [threads=0]
// Tuning overrides (environment, unset = DetectConfigForResolution): EVAL_SEEDS=1,4,9 (only these seeds),
// EVAL_MATCHES (matches per scene keypoint), EVAL_GROUP (minimum group size), EVAL_EPS_VOX (consensus epsilon
// [voxels]), EVAL_SHOT_VOX (SHOT support [voxels]), EVAL_MATCH_D2 (squared descriptor distance), EVAL_HYPS
// (refined hypotheses), EVAL_ISS_NMS_VOX, EVAL_ISS_SAL_VOX, EVAL_ISS_GAMMA, EVAL_SIFT_SCALE_VOX,
// EVAL_SIFT_CONTRAST, EVAL_SIFT_OCTAVES, EVAL_HARRIS_NMS_VOX (detector settings), EVAL_MODEL=fused.
#include "engine_fixture.hpp"  // test/recognition: the fused engines and the triplet model

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

namespace vr = voxfuse::recognition;
using namespace voxfuse;

namespace {

double EnvOr(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atof(v) : fallback;
}

}  // namespace

int main(int argc, char** argv) {
  const int num_seeds = argc > 1 ? std::atoi(argv[1]) : 10;
  const double voxel = argc > 2 ? std::atof(argv[2]) : 0.005;
  std::vector<vr::KeypointMethod> methods;
  std::stringstream names(argc > 3 ? argv[3] : "uniform,iss,harris,sift");
  for (std::string name; std::getline(names, name, ',');) methods.push_back(vr::ParseKeypointMethod(name));
  const int threads = argc > 4 ? std::atoi(argv[4]) : 0;

  const char* model_kind = std::getenv("EVAL_MODEL");  // "fused": test::TripletModelFused (default: exact scan)
  const PointCloud model = model_kind && std::string(model_kind) == "fused" ? test::TripletModelFused(voxel, threads)
                                                                            : test::TripletModel(voxel);
  std::vector<test::EngineCase> engines;
  std::vector<int> seeds;
  if (const char* list = std::getenv("EVAL_SEEDS")) {
    std::stringstream ss(list);
    for (std::string v; std::getline(ss, v, ',');) seeds.push_back(std::atoi(v.c_str()));
  } else {
    for (int s = 1; s <= num_seeds; ++s) seeds.push_back(s);
  }
  for (int s : seeds) engines.push_back(test::FuseEngine(static_cast<std::uint32_t>(s), voxel, 3, 3, threads));
  std::printf("model points %zu, voxel %.4f m, %d engines (3x3 viewpoints)\n", model.size(), voxel,
              static_cast<int>(seeds.size()));
  std::printf(
      "| detector | successes (<= 1 cm, <= 2 deg) | mean / max t err of successes [mm] | mean / max r err of successes "
      "[deg] | mean time [s] | failed seeds | wrong verified |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (auto method : methods) {
    auto config = test::EngineDetectConfig(method, voxel);
    config.num_threads = threads;
    config.match.max_matches_per_scene = static_cast<int>(EnvOr("EVAL_MATCHES", config.match.max_matches_per_scene));
    config.grouping.min_group_size = static_cast<int>(EnvOr("EVAL_GROUP", config.grouping.min_group_size));
    config.grouping.consensus_epsilon_m = voxel * EnvOr("EVAL_EPS_VOX", config.grouping.consensus_epsilon_m / voxel);
    config.shot.support_radius_m = voxel * EnvOr("EVAL_SHOT_VOX", config.shot.support_radius_m / voxel);
    config.match.max_squared_distance = static_cast<float>(EnvOr("EVAL_MATCH_D2", config.match.max_squared_distance));
    if (const char* g = std::getenv("EVAL_GROUPING"); g && std::string(g) == "greedy")
      config.grouping.strategy = vr::GroupingStrategy::kGreedy;
    config.max_groups = static_cast<size_t>(EnvOr("EVAL_MAX_GROUPS", static_cast<double>(config.max_groups)));
    config.max_hypotheses = static_cast<size_t>(EnvOr("EVAL_HYPS", static_cast<double>(config.max_hypotheses)));
    for (auto* k : {&config.scene_keypoints, &config.model_keypoints}) {
      k->iss.non_max_radius_m = voxel * EnvOr("EVAL_ISS_NMS_VOX", k->iss.non_max_radius_m / voxel);
      k->iss.salient_radius_m = voxel * EnvOr("EVAL_ISS_SAL_VOX", k->iss.salient_radius_m / voxel);
      k->iss.gamma21 = k->iss.gamma32 = EnvOr("EVAL_ISS_GAMMA", k->iss.gamma21);
      k->sift.min_scale_m = voxel * EnvOr("EVAL_SIFT_SCALE_VOX", k->sift.min_scale_m / voxel);
      k->sift.min_contrast = EnvOr("EVAL_SIFT_CONTRAST", k->sift.min_contrast);
      k->sift.num_octaves = static_cast<int>(EnvOr("EVAL_SIFT_OCTAVES", k->sift.num_octaves));
      k->harris.non_max_radius_m = voxel * EnvOr("EVAL_HARRIS_NMS_VOX", k->harris.non_max_radius_m / voxel);
    }
    const int num_seeds = static_cast<int>(seeds.size());
    int ok = 0;
    std::string failed;
    int wrong_verified = 0;  // verified instances more than 2 cm or 2 deg from the truth (over all seeds)
    double sum_t = 0, max_t = 0, sum_r = 0, max_r = 0, sum_time = 0;
    for (int s = 0; s < num_seeds; ++s) {
      const auto t0 = std::chrono::steady_clock::now();
      const vr::DetectResult result = vr::DetectPart(vr::DetectionScene::FromVolume(*engines[s].volume), model, config);
      const std::vector<vr::Instance>& inst = result.instances;
      const vr::DetectStats& st = result.stats;
      const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      sum_time += sec;
      test::PoseError e{1e9, 180.0};
      if (!inst.empty()) e = test::ErrorOf(inst.front().T_scene_model, engines[s].T_world_part);
      const bool good = !inst.empty() && e.translation_m <= 0.01 && e.rotation_deg <= 2.0;
      ok += good;
      for (const auto& i : inst) {
        const auto ei = test::ErrorOf(i.T_scene_model, engines[s].T_world_part);
        wrong_verified += i.verified && (ei.translation_m > 0.02 || ei.rotation_deg > 2.0);
      }
      if (!good) failed += (failed.empty() ? "" : ", ") + std::to_string(seeds[s]);
      if (good) {
        sum_t += e.translation_m;
        max_t = std::max(max_t, e.translation_m);
        sum_r += e.rotation_deg;
        max_r = std::max(max_r, e.rotation_deg);
      }
      std::fprintf(stderr,
                   "%s seed %d: %s t %.2f mm r %.2f deg score %.4f frac %.2f free %.2f verified %d | scene pts %zu kp "
                   "%zu/%zu corr %zu "
                   "groups %zu hyps %zu inst %zu | %.2f s\n",
                   vr::ToString(method).c_str(), seeds[s], good ? "OK  " : "FAIL", e.translation_m * 1e3,
                   e.rotation_deg, inst.empty() ? -1.0 : inst.front().score,
                   inst.empty() ? 0.0 : inst.front().surface_fraction,
                   inst.empty() ? 0.0 : inst.front().free_space_fraction, inst.empty() ? 0 : int(inst.front().verified),
                   st.scene_points, st.scene_keypoints, st.model_keypoints, st.correspondences, st.groups,
                   st.hypotheses, inst.size(), sec);
      if (std::getenv("EVAL_VERBOSE"))
        for (const auto& i : inst) {
          const auto ei = test::ErrorOf(i.T_scene_model, engines[s].T_world_part);
          std::fprintf(stderr,
                       "    t %.1f mm r %.1f deg score %.4f frac %.2f free %.2f verified %d inliers %zu group %zu\n",
                       ei.translation_m * 1e3, ei.rotation_deg, i.score, i.surface_fraction, i.free_space_fraction,
                       int(i.verified), i.inliers, i.group_size);
        }
    }
    const double n_ok = std::max(1, ok);
    std::printf("| %s | %d/%d | %.2f / %.2f | %.2f / %.2f | %.2f | %s | %d |\n", vr::ToString(method).c_str(), ok,
                num_seeds, 1e3 * sum_t / n_ok, 1e3 * max_t, sum_r / n_ok, max_r, sum_time / num_seeds,
                failed.empty() ? "-" : failed.c_str(), wrong_verified);
  }
  return 0;
}
