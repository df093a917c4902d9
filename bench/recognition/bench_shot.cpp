// SHOT side by side: voxfuse ComputeShot vs PCL 1.13 SHOTEstimationOMP on the same real scene, keypoints, normals,
// radius and thread count (both build their own kd-tree inside the timed region); plus keypoint detector timings.
#include "bench_data.hpp"
#include "voxfuse/core/normals.hpp"
#include "voxfuse/io/point_cloud_io.hpp"
#include "voxfuse/recognition/keypoints.hpp"
#include "voxfuse/recognition/shot.hpp"

#include <benchmark/benchmark.h>
#include <pcl/console/print.h>
#include <pcl/features/shot_omp.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <memory>

namespace {

constexpr const char* kScene = "pcl_object_recognition/milk_cartoon_all_small_clorox.pcd";
constexpr double kShotRadius = 0.02;     // PCL correspondence-grouping tutorial: descr_rad
constexpr double kKeypointVoxel = 0.01;  // denser than the tutorial's scene_ss (0.03) for a steadier timing

struct Data {
  voxfuse::PointCloud scene;  // finite points with normals (1 cm PCA, oriented to the sensor)
  std::vector<Eigen::Vector3d> keypoints;
  pcl::PointCloud<pcl::PointXYZ>::Ptr pcl_surface{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::PointCloud<pcl::PointXYZ>::Ptr pcl_keypoints{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::PointCloud<pcl::Normal>::Ptr pcl_normals{new pcl::PointCloud<pcl::Normal>};
};

const Data* GetData() {
  static std::unique_ptr<Data> data = []() -> std::unique_ptr<Data> {
    if (!voxfuse::bench::HaveData(kScene)) return nullptr;
    pcl::console::setVerbosityLevel(pcl::console::L_ERROR);  // PCL warns per keypoint with a NaN normal nearby
    auto d = std::make_unique<Data>();
    d->scene = voxfuse::io::ReadPointCloud(voxfuse::bench::DataPath(kScene));
    d->scene.normals.clear();
    d->scene.colors.clear();
    voxfuse::NormalEstimationConfig normals;
    normals.radius_m = 0.01;
    voxfuse::EstimateNormals(d->scene, normals);
    d->keypoints = voxfuse::recognition::Gather(d->scene.points,
                                                voxfuse::recognition::UniformSampling(d->scene, {kKeypointVoxel}));
    for (size_t i = 0; i < d->scene.size(); ++i) {
      const Eigen::Vector3f p = d->scene.points[i].cast<float>(), n = d->scene.normals[i].cast<float>();
      d->pcl_surface->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
      d->pcl_normals->push_back(pcl::Normal(n.x(), n.y(), n.z()));
    }
    for (const auto& k : d->keypoints)
      d->pcl_keypoints->push_back(pcl::PointXYZ(float(k.x()), float(k.y()), float(k.z())));
    return d;
  }();
  return data.get();
}

void BM_Shot_Voxfuse(benchmark::State& state) {
  const Data* d = GetData();
  if (!d) return state.SkipWithError("dataset missing");
  voxfuse::recognition::ShotConfig config;
  config.support_radius_m = kShotRadius;
  config.num_threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    auto result = voxfuse::recognition::ComputeShot(d->scene, d->keypoints, config);
    benchmark::DoNotOptimize(result.descriptors.data());
  }
  state.counters["keypoints"] = static_cast<double>(d->keypoints.size());
  state.counters["surface_points"] = static_cast<double>(d->scene.size());
}

void BM_Shot_Pcl(benchmark::State& state) {
  const Data* d = GetData();
  if (!d) return state.SkipWithError("dataset missing");
  for (auto _ : state) {
    pcl::SHOTEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::SHOT352> shot(static_cast<unsigned>(state.range(0)));
    shot.setRadiusSearch(kShotRadius);
    shot.setInputCloud(d->pcl_keypoints);
    shot.setSearchSurface(d->pcl_surface);
    shot.setInputNormals(d->pcl_normals);
    pcl::PointCloud<pcl::SHOT352> out;
    shot.compute(out);
    benchmark::DoNotOptimize(out.points.data());
  }
  state.counters["keypoints"] = static_cast<double>(d->keypoints.size());
}

void BM_Keypoints(benchmark::State& state) {
  const Data* d = GetData();
  if (!d) return state.SkipWithError("dataset missing");
  voxfuse::recognition::KeypointConfig config;
  config.method = static_cast<voxfuse::recognition::KeypointMethod>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  config.uniform.voxel_size_m = kKeypointVoxel;
  config.iss.num_threads = config.harris.num_threads = config.sift.num_threads = threads;
  size_t count = 0;
  for (auto _ : state) {
    const auto kp = voxfuse::recognition::DetectKeypoints(d->scene, config);
    count = kp.size();
    benchmark::DoNotOptimize(kp.data());
  }
  state.SetLabel(voxfuse::recognition::ToString(config.method));
  state.counters["keypoints"] = static_cast<double>(count);
}

BENCHMARK(BM_Shot_Voxfuse)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(BM_Shot_Pcl)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(BM_Keypoints)
    ->ArgsProduct({{0, 1, 2, 3}, {1, 2}})
    ->ArgNames({"method", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
