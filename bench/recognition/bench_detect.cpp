// Whole detection on PCL's correspondence-grouping tutorial scene (milk_cartoon_all_small_clorox.pcd, 235k finite
// points; model milk.pcd, 13.7k points), the tutorial's parameters (normal radius 6 mm, uniform keypoints every
// 1 cm on the model and 3 cm on the scene, SHOT radius 2 cm, descriptor threshold 0.25, consensus 1 cm, groups of
// 5), the same thread count on both sides; the timed loop starts from the loaded clouds on both sides.
//  - PCL 1.13: NormalEstimationOMP (model and scene) + UniformSampling + SHOTEstimationOMP + KdTreeFLANN nearest
//    descriptor + GeometricConsistencyGrouping::recognize (grouping, then a RANSAC pose per group). No refinement,
//    no verification.
//  - voxfuse DetectPart: drops non-finite points, PCA normals (model and scene) + uniform keypoints + SHOT +
//    exact nearest descriptor + geometric-consistency grouping + RANSAC per group, then for EVERY hypothesis
//    (15 here) point-to-plane ICP (1 cm -> 5 mm, on at most 1000 evenly voxelised model points) and verification
//    of all 13.7k model points against the scene (mean truncated nearest-neighbour distance, surface fraction),
//    ranking and duplicate merging. It does strictly more work than PCL's pipeline.
// Both report process CPU time (all threads) next to wall time; the counters give voxfuse's stage times (wall
// seconds of the last iteration) and the best instance's pose and score (equal for 1 and 2 threads).
#include <bench_data.hpp>

#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/recognition/detect.hpp>
#include <voxfuse/recognition/part_model.hpp>

#include <benchmark/benchmark.h>
#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/correspondence.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/features/shot_omp.h>
#include <pcl/filters/uniform_sampling.h>
#include <pcl/io/pcd_io.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/recognition/cg/geometric_consistency.h>

#include <cmath>
#include <vector>

namespace vr = voxfuse::recognition;
using namespace voxfuse;

namespace {

constexpr const char* kScene = "pcl_object_recognition/milk_cartoon_all_small_clorox.pcd";
constexpr const char* kModel = "pcl_object_recognition/milk.pcd";
constexpr double kModelSs = 0.01, kSceneSs = 0.03, kShotRadius = 0.02, kCgSize = 0.01, kNormalRadius = 0.006;
constexpr int kCgThreshold = 5;

vr::DetectConfig Config(int threads) {
  vr::DetectConfig c;
  c.model_keypoints.uniform.voxel_size_m = kModelSs;
  c.scene_keypoints.uniform.voxel_size_m = kSceneSs;
  c.normals.radius_m = kNormalRadius;
  c.shot.support_radius_m = kShotRadius;
  c.grouping.consensus_epsilon_m = kCgSize;
  c.grouping.min_group_size = kCgThreshold;
  c.ransac.inlier_threshold_m = kCgSize;
  c.verification.near_surface_m = 0.005;
  c.num_threads = threads;
  return c;
}

void BM_Voxfuse_DetectPart(benchmark::State& state) {
  if (!bench::HaveData(kScene)) return state.SkipWithError("dataset missing");
  const PointCloud scene = io::ReadPointCloud(bench::DataPath(kScene));
  const PointCloud model = io::ReadPointCloud(bench::DataPath(kModel));  // normals estimated inside, as PCL
  const auto config = Config(static_cast<int>(state.range(0)));
  vr::DetectResult result;
  for (auto _ : state) {
    result = vr::DetectPart(vr::DetectionScene::FromCloud(scene), model, config);
    benchmark::DoNotOptimize(result.instances.data());
  }
  const std::vector<vr::Instance>& found = result.instances;
  const vr::DetectStats& st = result.stats;
  size_t verified = 0;
  for (const auto& inst : found) verified += inst.verified;
  state.counters["instances"] = static_cast<double>(found.size());
  state.counters["verified"] = static_cast<double>(verified);
  if (!found.empty()) {
    state.counters["best_tx_mm"] = 1e3 * found.front().T_scene_model.translation().x();
    state.counters["best_score_mm"] = 1e3 * found.front().score;
    state.counters["best_frac"] = found.front().surface_fraction;
  }
  // Wall-clock seconds of the last iteration's stages (DetectStats), for profiling.
  state.counters["s_prepare"] = st.seconds_prepare;
  state.counters["s_shot"] = st.seconds_shot;
  state.counters["s_match"] = st.seconds_match;
  state.counters["s_group"] = st.seconds_group;
  state.counters["s_refine"] = st.seconds_refine;
  state.counters["hyps"] = static_cast<double>(st.hypotheses);
  state.counters["corr"] = static_cast<double>(st.correspondences);
}

using PointT = pcl::PointXYZ;
using Cloud = pcl::PointCloud<PointT>;

void BM_Pcl_CorrespondenceGrouping(benchmark::State& state) {
  if (!bench::HaveData(kScene)) return state.SkipWithError("dataset missing");
  Cloud::Ptr scene_raw(new Cloud), model(new Cloud), scene(new Cloud);
  pcl::io::loadPCDFile(bench::DataPath(kScene).string(), *scene_raw);
  pcl::io::loadPCDFile(bench::DataPath(kModel).string(), *model);
  for (const auto& p : scene_raw->points)  // the same finite points voxfuse reads
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) scene->push_back(p);
  const int threads = static_cast<int>(state.range(0));
  pcl::console::setVerbosityLevel(pcl::console::L_ERROR);  // SHOT warns per keypoint about NaN normals
  size_t instances = 0;
  for (auto _ : state) {
    auto normals_of = [&](const Cloud::Ptr& cloud) {
      pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
      pcl::NormalEstimationOMP<PointT, pcl::Normal> ne(threads);
      ne.setRadiusSearch(kNormalRadius);
      ne.setInputCloud(cloud);
      ne.compute(*normals);
      return normals;
    };
    auto keypoints_of = [&](const Cloud::Ptr& cloud, double size) {
      Cloud::Ptr kp(new Cloud);
      pcl::UniformSampling<PointT> us;
      us.setInputCloud(cloud);
      us.setRadiusSearch(size);
      us.filter(*kp);
      return kp;
    };
    auto shot_of = [&](const Cloud::Ptr& kp, const Cloud::Ptr& surface, const pcl::PointCloud<pcl::Normal>::Ptr& n) {
      pcl::PointCloud<pcl::SHOT352>::Ptr d(new pcl::PointCloud<pcl::SHOT352>);
      pcl::SHOTEstimationOMP<PointT, pcl::Normal, pcl::SHOT352> shot(threads);
      shot.setRadiusSearch(kShotRadius);
      shot.setInputCloud(kp);
      shot.setInputNormals(n);
      shot.setSearchSurface(surface);
      shot.compute(*d);
      return d;
    };
    const auto model_n = normals_of(model);
    const auto scene_n = normals_of(scene);
    const auto model_kp = keypoints_of(model, kModelSs);
    const auto scene_kp = keypoints_of(scene, kSceneSs);
    const auto model_d = shot_of(model_kp, model, model_n);
    const auto scene_d = shot_of(scene_kp, scene, scene_n);
    pcl::CorrespondencesPtr corr(new pcl::Correspondences);
    pcl::KdTreeFLANN<pcl::SHOT352> match;
    match.setInputCloud(model_d);
    std::vector<int> idx(1);
    std::vector<float> d2(1);
    for (size_t i = 0; i < scene_d->size(); ++i) {
      if (!std::isfinite(scene_d->at(i).descriptor[0])) continue;
      if (match.nearestKSearch(scene_d->at(i), 1, idx, d2) == 1 && d2[0] < 0.25f)
        corr->push_back(pcl::Correspondence(idx[0], static_cast<int>(i), d2[0]));
    }
    std::vector<Eigen::Matrix4f, Eigen::aligned_allocator<Eigen::Matrix4f>> poses;
    std::vector<pcl::Correspondences> clustered;
    pcl::GeometricConsistencyGrouping<PointT, PointT> gc;
    gc.setGCSize(kCgSize);
    gc.setGCThreshold(kCgThreshold);
    gc.setInputCloud(model_kp);
    gc.setSceneCloud(scene_kp);
    gc.setModelSceneCorrespondences(corr);
    gc.recognize(poses, clustered);
    instances = poses.size();
    benchmark::DoNotOptimize(poses.data());
  }
  state.counters["instances"] = static_cast<double>(instances);
}

}  // namespace

BENCHMARK(BM_Voxfuse_DetectPart)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(BM_Pcl_CorrespondenceGrouping)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK_MAIN();
