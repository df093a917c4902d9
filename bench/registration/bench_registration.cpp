// Registration speed. (1) Point-to-SDF tracking of 640x480 depth frames (back-project + RegisterToSdf) against
// a fused room map. (2) Point-to-plane ICP on the real lidar pair vs PCL 1.13 IterativeClosestPoint and
// GeneralizedIterativeClosestPoint, same clouds, accuracy against relative.txt reported as counters.
#include "bench_data.hpp"

#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>
#include <voxfuse/registration/cloud_prep.hpp>
#include <voxfuse/registration/icp.hpp>
#include <voxfuse/registration/tracking.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <benchmark/benchmark.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>

#include <memory>

namespace voxfuse {
namespace {

// ---------------------------------------------------------------------------------------------------------------
// (1) Point-to-SDF tracking.

struct TrackingFixture {
  sim::DepthCameraConfig camera;
  std::vector<Pose> truth;
  std::vector<DepthImage> frames;
  std::unique_ptr<Volume> volume;

  TrackingFixture() {
    const sim::Scene scene = sim::MakeRoomScene(5);
    truth = sim::RoomViewpoints(30);
    volume = std::make_unique<Volume>(VolumeConfig{0.02, 0.08, "m"});
    for (size_t i = 0; i < truth.size(); ++i) {
      frames.push_back(sim::RenderDepth(scene, camera, truth[i], static_cast<std::uint32_t>(i)));
      IntegrateDepth(*volume, frames.back(), camera.camera, truth[i]);
    }
  }
  static TrackingFixture& Get() {
    static TrackingFixture fixture;
    return fixture;
  }
};

/// One tracking step per iteration: back-project frame i (stride 4) and register it from pose i-1 (the
/// prediction a tracker without a motion model would use: 2-3 cm and ~2 degrees away).
void BM_SdfTrackingFrame640x480(benchmark::State& state) {
  TrackingFixture& f = TrackingFixture::Get();
  const TrackingConfig tc;
  SdfRegistrationConfig rc = tc.registration;
  rc.num_threads = static_cast<int>(state.range(0));
  rc.kernel.scale_m = 0.02;
  size_t i = 1, frames = 0;
  double max_error_m = 0.0;
  for (auto _ : state) {
    const auto points = BackProjectDepth(f.frames[i], f.camera.camera, tc.pixel_stride, 0.1, 5.0);
    const RegistrationResult r = RegisterToSdf(*f.volume, points, f.truth[i - 1], rc);
    benchmark::DoNotOptimize(r);
    max_error_m = std::max(max_error_m, (r.T_target_source.translation() - f.truth[i].translation()).norm());
    i = i + 1 < f.frames.size() ? i + 1 : 1;
    ++frames;
  }
  state.counters["frames_per_second"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.counters["max_error_mm"] = max_error_m * 1000.0;
}
BENCHMARK(BM_SdfTrackingFrame640x480)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

/// The whole tracker step: register and integrate (the map grows by one frame per iteration).
void BM_TrackAndFuseFrame640x480(benchmark::State& state) {
  TrackingFixture& f = TrackingFixture::Get();
  TrackingConfig tc;
  tc.registration.num_threads = tc.depth_integration.num_threads = static_cast<int>(state.range(0));
  tc.registration.kernel.scale_m = 0.02;
  size_t frames = 0;
  for (auto _ : state) {
    state.PauseTiming();
    Volume volume(VolumeConfig{0.02, 0.08, "m"});
    FrameToModelTracker tracker(volume, tc, f.truth[0]);
    tracker.AddDepthFrame(f.frames[0], f.camera.camera);
    state.ResumeTiming();
    for (size_t i = 1; i < 11; ++i) benchmark::DoNotOptimize(tracker.AddDepthFrame(f.frames[i], f.camera.camera));
    frames += 10;
  }
  state.counters["frames_per_second"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TrackAndFuseFrame640x480)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// ---------------------------------------------------------------------------------------------------------------
// (2) Lidar pair: voxfuse point-to-plane vs PCL ICP / GICP.

struct LidarFixture {
  bool ok = false;
  PointCloud source, target, source_down;
  Pose T_reference = Pose::Identity();
  pcl::PointCloud<pcl::PointXYZ>::Ptr pcl_source{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::PointCloud<pcl::PointXYZ>::Ptr pcl_source_down{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::PointCloud<pcl::PointXYZ>::Ptr pcl_target{new pcl::PointCloud<pcl::PointXYZ>};

  static void ToPcl(const PointCloud& in, pcl::PointCloud<pcl::PointXYZ>& out) {
    for (const auto& p : in.points)
      out.push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())));
  }
  LidarFixture() {
    if (!bench::HaveData("lidar_pair_fast_gicp/relative.txt")) return;
    target = io::ReadPointCloud(bench::DataPath("lidar_pair_fast_gicp/251370668.pcd"));
    source = io::ReadPointCloud(bench::DataPath("lidar_pair_fast_gicp/251371071.pcd"));
    T_reference = io::ReadPoseMatrix(bench::DataPath("lidar_pair_fast_gicp/relative.txt"));
    source_down = VoxelDownsample(source, 0.05);
    ToPcl(source, *pcl_source);
    ToPcl(source_down, *pcl_source_down);
    ToPcl(target, *pcl_target);
    ok = true;
  }
  static LidarFixture& Get() {
    static LidarFixture fixture;
    return fixture;
  }
  void Report(benchmark::State& state, const Pose& T) const {
    state.counters["trans_err_cm"] = (T.translation() - T_reference.translation()).norm() * 100.0;
    state.counters["rot_err_deg"] = Eigen::AngleAxisd((T.inverse() * T_reference).rotation()).angle() * 180.0 / M_PI;
  }
};

/// range(0) = threads, range(1) = 1: the source is the 0.05 m voxel-downsampled copy given to PCL too.
void BM_VoxfusePointToPlane(benchmark::State& state) {
  LidarFixture& f = LidarFixture::Get();
  if (!f.ok) return state.SkipWithError("lidar_pair_fast_gicp missing");
  IcpConfig c;
  c.max_correspondence_distance_m = 1.0;
  c.final_correspondence_distance_m = 0.05;
  c.source_voxel_m = state.range(1) ? 0.0 : 0.05;  // the downsampled input is already at 0.05 m
  c.num_threads = static_cast<int>(state.range(0));
  const PointCloud& source = state.range(1) ? f.source_down : f.source;
  RegistrationResult r;
  for (auto _ : state) r = IcpPointToPlane(source, f.target, Pose::Identity(), c);
  state.counters["iterations"] = r.iterations;
  f.Report(state, r.T_target_source);
}
BENCHMARK(BM_VoxfusePointToPlane)->Args({1, 0})->Args({2, 0})->Args({1, 1})->Args({2, 1})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

template <typename Registration>
void RunPcl(benchmark::State& state, Registration& reg) {
  LidarFixture& f = LidarFixture::Get();
  if (!f.ok) return state.SkipWithError("lidar_pair_fast_gicp missing");
  reg.setInputSource(state.range(1) ? f.pcl_source_down : f.pcl_source);
  reg.setInputTarget(f.pcl_target);
  reg.setMaxCorrespondenceDistance(1.0);
  reg.setMaximumIterations(64);
  reg.setTransformationEpsilon(1e-8);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  for (auto _ : state) reg.align(aligned);  // includes PCL's target kd-tree build, like voxfuse's
  Pose T = Pose::Identity();
  T.matrix() = reg.getFinalTransformation().template cast<double>();
  state.counters["iterations"] = 0;
  f.Report(state, T);
}

void BM_PclIcp(benchmark::State& state) {
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  RunPcl(state, icp);
}
BENCHMARK(BM_PclIcp)->Args({1, 0})->Args({1, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PclGicp(benchmark::State& state) {
  pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
  RunPcl(state, gicp);
}
BENCHMARK(BM_PclGicp)->Args({1, 0})->Args({1, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace voxfuse

BENCHMARK_MAIN();
