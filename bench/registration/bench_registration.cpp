// Registration speed. (1) Point-to-SDF tracking of 640x480 depth frames (back-project + RegisterToSdf) against
// a fused room map. (2) Point-to-plane ICP on the real lidar pair vs small_gicp (when built with its peer folder)
// and PCL 1.13 IterativeClosestPoint / GeneralizedIterativeClosestPoint, same clouds, accuracy against
// relative.txt reported as counters.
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

#ifdef VOXFUSE_HAVE_SMALL_GICP
#include <small_gicp/registration/registration_helper.hpp>
#endif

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
// (2) Lidar pair: voxfuse point-to-plane vs PCL ICP / GICP, every method on the SAME input clouds.
//
// Inputs (range(1)), prepared once outside the timed region and handed to every method:
//   0 raw: the two scans as recorded (69792 -> 69088 points);
//   1 cropped: points closer than 1.5 m to the sensor removed from both scans (about 5000 per scan lie within 1 m:
//     returns from the vehicle / sensor mount that move with the sensor and pull every method towards identity);
//   2 cropped + both clouds voxel-downsampled at 0.1 m (centroids), the preprocessing fast_gicp's benchmark uses.
// Threads: range(0). PCL 1.13's IterativeClosestPoint and GeneralizedIterativeClosestPoint have no thread
// option (single-threaded); their 2-thread rows are the same single-threaded runs, listed for the ratio.
// Timed: everything a registration call does (kd-trees, normals / covariances, iterations) for every method;
// voxfuse's lidar settings include its min_range_m crop (1.5 m, a no-op on the cropped inputs) inside the call.
// Accuracy counters: translation / rotation error against relative.txt and against small_gicp's estimate.

constexpr double kCropRadiusM = 1.5;
constexpr double kInputVoxelM = 0.1;

struct LidarInputs {
  PointCloud source, target;
  pcl::PointCloud<pcl::PointXYZ>::Ptr pcl_source{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::PointCloud<pcl::PointXYZ>::Ptr pcl_target{new pcl::PointCloud<pcl::PointXYZ>};
};

struct LidarFixture {
  bool ok = false;
  LidarInputs inputs[3];
  Pose T_reference = Pose::Identity(), T_small_gicp = Pose::Identity();

  static void ToPcl(const PointCloud& in, pcl::PointCloud<pcl::PointXYZ>& out) {
    for (const auto& p : in.points)
      out.push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())));
  }
  LidarFixture() {
    if (!bench::HaveData("lidar_pair_fast_gicp/relative.txt")) return;
    const PointCloud target = io::ReadPointCloud(bench::DataPath("lidar_pair_fast_gicp/251370668.pcd"));
    const PointCloud source = io::ReadPointCloud(bench::DataPath("lidar_pair_fast_gicp/251371071.pcd"));
    T_reference = io::ReadPoseMatrix(bench::DataPath("lidar_pair_fast_gicp/relative.txt"));
    T_small_gicp = io::ReadPoseMatrix(bench::DataPath("lidar_pair_fast_gicp/small_gicp_T_target_source.txt"));
    inputs[0].source = source;
    inputs[0].target = target;
    inputs[1].source = CropNearSensor(source, kCropRadiusM);
    inputs[1].target = CropNearSensor(target, kCropRadiusM);
    inputs[2].source = VoxelDownsample(inputs[1].source, kInputVoxelM);
    inputs[2].target = VoxelDownsample(inputs[1].target, kInputVoxelM);
    for (LidarInputs& in : inputs) {
      ToPcl(in.source, *in.pcl_source);
      ToPcl(in.target, *in.pcl_target);
    }
    ok = true;
  }
  static LidarFixture& Get() {
    static LidarFixture fixture;
    return fixture;
  }
  void Report(benchmark::State& state, const Pose& T) const {
    state.counters["trans_err_cm"] = (T.translation() - T_reference.translation()).norm() * 100.0;
    state.counters["rot_err_deg"] = Eigen::AngleAxisd((T.inverse() * T_reference).rotation()).angle() * 180.0 / M_PI;
    state.counters["vs_small_gicp_cm"] = (T.translation() - T_small_gicp.translation()).norm() * 100.0;
    state.counters["source_points"] = static_cast<double>(inputs[state.range(1)].source.size());
  }
};

/// The lidar settings `voxfuse register --method plane` is documented with (registration/README.md).
IcpPointToPlaneConfig LidarIcpConfig(PlaneObjective objective, int threads) {
  IcpPointToPlaneConfig c;
  c.max_correspondence_distance_m = 1.0;
  c.final_correspondence_distance_m = 0.25;
  c.plane_objective = objective;
  c.min_range_m = kCropRadiusM;     // the ego returns: inside the timed call, so the raw rows include the crop
  c.coarse_stride_per_relax = 1.0;  // the 0.5 m stage on every 2nd source point, the 1 m stage on every 4th
  c.translation_eps_m = 1e-4;       // stop at 0.1 mm / 1e-4 rad updates: 100x below the references' disagreement
  c.rotation_eps_rad = 1e-4;
  c.num_threads = threads;
  return c;
}

/// GICP's own problem for comparison of answers: plane-to-plane, one stage at PCL's 1.0 m correspondence distance,
/// plain least squares, 20-neighbour covariances (the ego crop and stopping rule as above).
IcpPointToPlaneConfig GicpLikeConfig(int threads) {
  IcpPointToPlaneConfig c = LidarIcpConfig(PlaneObjective::kPlaneToPlane, threads);
  c.final_correspondence_distance_m = c.max_correspondence_distance_m;
  c.kernel = RobustKernel{RobustKernelType::kNone, 0.0};
  c.normal_k_neighbors = 20;
  return c;
}

template <PlaneObjective kObjective, bool kGicpLike = false>
void BM_VoxfuseIcp(benchmark::State& state) {
  LidarFixture& f = LidarFixture::Get();
  if (!f.ok) return state.SkipWithError("lidar_pair_fast_gicp missing");
  const LidarInputs& in = f.inputs[state.range(1)];
  const int threads = static_cast<int>(state.range(0));
  const IcpPointToPlaneConfig c = kGicpLike ? GicpLikeConfig(threads) : LidarIcpConfig(kObjective, threads);
  RegistrationResult r;
  for (auto _ : state) r = IcpPointToPlane(in.source, in.target, Pose::Identity(), c);
  state.counters["iterations"] = r.iterations;
  f.Report(state, r.T_target_source);
}
void BM_VoxfusePointToPlane(benchmark::State& state) { BM_VoxfuseIcp<PlaneObjective::kPointToPlane>(state); }
void BM_VoxfusePlaneToPlane(benchmark::State& state) { BM_VoxfuseIcp<PlaneObjective::kPlaneToPlane>(state); }
BENCHMARK(BM_VoxfusePointToPlane)
    ->ArgsProduct({{1, 2}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(BM_VoxfusePlaneToPlane)
    ->ArgsProduct({{1, 2}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
void BM_VoxfuseGicpLike(benchmark::State& state) { BM_VoxfuseIcp<PlaneObjective::kPlaneToPlane, true>(state); }
BENCHMARK(BM_VoxfuseGicpLike)
    ->ArgsProduct({{1}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

/// `voxfuse register --lidar` (cli/cmd_register.cpp): both clouds voxel-downsampled at 0.1 m with the 1.5 m ego
/// crop in the same pass, 1 m -> 0.1 m, steps stop below 1e-3 m / 1e-3 rad at the final stage (small_gicp's
/// own thresholds are 1e-3 m / 0.1 deg).
IcpPointToPlaneConfig LidarPresetConfig(int threads) {
  IcpPointToPlaneConfig c;
  c.max_correspondence_distance_m = 1.0;
  c.final_correspondence_distance_m = 0.1;
  c.source_voxel_m = c.target_voxel_m = 0.1;
  c.min_range_m = kCropRadiusM;
  c.translation_eps_m = c.rotation_eps_rad = 1e-3;
  c.num_threads = threads;
  return c;
}

void BM_VoxfuseLidarPreset(benchmark::State& state) {
  LidarFixture& f = LidarFixture::Get();
  if (!f.ok) return state.SkipWithError("lidar_pair_fast_gicp missing");
  const LidarInputs& in = f.inputs[state.range(1)];
  const IcpPointToPlaneConfig c = LidarPresetConfig(static_cast<int>(state.range(0)));
  RegistrationResult r;
  for (auto _ : state) r = IcpPointToPlane(in.source, in.target, Pose::Identity(), c);
  state.counters["iterations"] = r.iterations;
  f.Report(state, r.T_target_source);
}
BENCHMARK(BM_VoxfuseLidarPreset)
    ->ArgsProduct({{1, 2}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

#ifdef VOXFUSE_HAVE_SMALL_GICP
/// small_gicp (koide3/small_gicp aea1313) end to end as its own helper runs it and as small_gicp_pair times it:
/// both clouds voxel-downsampled at 0.1 m, 20-neighbour normals / covariances, kd-trees, align from identity with
/// its defaults (max correspondence 1 m, at most 20 iterations, 1e-3 m / 0.1 deg). range(2): 0 point-to-plane,
/// 1 GICP. It has no ego crop: on the raw input it sees the vehicle returns (the comparison).
void BM_SmallGicp(benchmark::State& state) {
  LidarFixture& f = LidarFixture::Get();
  if (!f.ok) return state.SkipWithError("lidar_pair_fast_gicp missing");
  const LidarInputs& in = f.inputs[state.range(1)];
  const int threads = static_cast<int>(state.range(0));
  small_gicp::RegistrationSetting setting;
  setting.type = state.range(2) == 0 ? small_gicp::RegistrationSetting::PLANE_ICP : small_gicp::RegistrationSetting::GICP;
  setting.num_threads = threads;
  setting.max_correspondence_distance = 1.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  size_t iterations = 0;
  for (auto _ : state) {
    auto [target, target_tree] = small_gicp::preprocess_points(in.target.points, kInputVoxelM, 20, threads);
    auto [source, source_tree] = small_gicp::preprocess_points(in.source.points, kInputVoxelM, 20, threads);
    const auto r = small_gicp::align(*target, *source, *target_tree, Eigen::Isometry3d::Identity(), setting);
    T = r.T_target_source;
    iterations = r.iterations;
  }
  state.counters["iterations"] = static_cast<double>(iterations);
  Pose pose = Pose::Identity();
  pose.matrix() = T.matrix();
  f.Report(state, pose);
}
BENCHMARK(BM_SmallGicp)
    ->ArgsProduct({{1, 2}, {0, 1, 2}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
#endif

/// PCL peers: same 1.0 m correspondence distance, at most 64 outer iterations, PCL's own default convergence
/// thresholds except ICP's transformation epsilon, 1e-8 (ICP: else PCL's relative-MSE criterion; GICP: transformation
/// epsilon 5e-4, rotation epsilon 2e-3, 20 BFGS iterations, 20 neighbours for covariances).
template <typename Registration>
void RunPcl(benchmark::State& state, Registration& reg) {
  LidarFixture& f = LidarFixture::Get();
  if (!f.ok) return state.SkipWithError("lidar_pair_fast_gicp missing");
  const LidarInputs& in = f.inputs[state.range(1)];
  reg.setInputSource(in.pcl_source);
  reg.setInputTarget(in.pcl_target);
  reg.setMaxCorrespondenceDistance(1.0);
  reg.setMaximumIterations(64);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  for (auto _ : state) {
    // New input pointers force PCL to rebuild its kd-trees (and GICP its covariances) on every call, as voxfuse does.
    reg.setInputSource(in.pcl_source);
    reg.setInputTarget(in.pcl_target);
    reg.align(aligned);
  }
  Pose T = Pose::Identity();
  T.matrix() = reg.getFinalTransformation().template cast<double>();
  f.Report(state, T);
}

void BM_PclIcp(benchmark::State& state) {
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  icp.setTransformationEpsilon(1e-8);
  RunPcl(state, icp);
}
BENCHMARK(BM_PclIcp)
    ->ArgsProduct({{1}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

void BM_PclGicp(benchmark::State& state) {
  pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
  RunPcl(state, gicp);
}
BENCHMARK(BM_PclGicp)
    ->ArgsProduct({{1}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

}  // namespace
}  // namespace voxfuse

BENCHMARK_MAIN();
