// Reader speed, voxfuse vs PCL 1.13 on the same files (same process, page cache warm):
//   PCD binary_compressed (organised Kinect scene, 307200 points with NaNs), PCD binary (69088-point lidar scan),
//   PLY binary (258342 points), PLY ascii CRLF (Stanford bunny, 40256 points + range_grid).
// voxfuse returns double-precision points with NaNs dropped; PCL returns pcl::PointXYZ (float) keeping NaNs
// (organised) - each side does its library's natural job. Counter "points" is what each reader delivered.
// Also: 16-bit depth PNG read (voxfuse ReadDepthPng = OpenCV decode + conversion to metres) vs bare cv::imread.
#include "bench_data.hpp"

#include <voxfuse/io/image_io.hpp>
#include <voxfuse/io/point_cloud_io.hpp>

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace voxfuse {
namespace {

const char* kFiles[] = {"pcl_object_recognition/milk_cartoon_all_small_clorox.pcd",
                        "lidar_pair_fast_gicp/251370668.pcd", "3dmatch_redkitchen_pair/cloud_bin_0.ply",
                        "stanford_bunny_scans/bun000.ply"};

void BM_Voxfuse_ReadCloud(benchmark::State& state) {
  const std::string relative = kFiles[state.range(0)];
  if (!bench::HaveData(relative)) return state.SkipWithError("dataset missing");
  const auto path = bench::DataPath(relative);
  size_t points = 0;
  for (auto _ : state) {
    const PointCloud cloud = io::ReadPointCloud(path);
    points = cloud.size();
    benchmark::DoNotOptimize(cloud.points.data());
  }
  state.counters["points"] = static_cast<double>(points);
  state.SetLabel(relative);
}

void BM_Pcl_ReadCloud(benchmark::State& state) {
  const std::string relative = kFiles[state.range(0)];
  if (!bench::HaveData(relative)) return state.SkipWithError("dataset missing");
  const std::string path = bench::DataPath(relative).string();
  const bool pcd = path.size() > 4 && path.substr(path.size() - 4) == ".pcd";
  size_t points = 0;
  for (auto _ : state) {
    pcl::PointCloud<pcl::PointXYZ> cloud;
    const int status = pcd ? pcl::io::loadPCDFile(path, cloud) : pcl::io::loadPLYFile(path, cloud);
    if (status != 0) return state.SkipWithError("PCL failed to read the file");
    points = cloud.size();
    benchmark::DoNotOptimize(cloud.points.data());
  }
  state.counters["points"] = static_cast<double>(points);
  state.SetLabel(relative);
}

BENCHMARK(BM_Voxfuse_ReadCloud)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Pcl_ReadCloud)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

const char* kDepthPng = "sevenscenes_tsdf_fusion/frames/frame-000000.depth.png";

void BM_Voxfuse_ReadDepthPng(benchmark::State& state) {
  if (!bench::HaveData(kDepthPng)) return state.SkipWithError("dataset missing");
  const auto path = bench::DataPath(kDepthPng);
  for (auto _ : state) benchmark::DoNotOptimize(io::ReadDepthPng(path, 1000.0).data.data());
}

void BM_OpenCv_Imread16(benchmark::State& state) {
  if (!bench::HaveData(kDepthPng)) return state.SkipWithError("dataset missing");
  const std::string path = bench::DataPath(kDepthPng).string();
  for (auto _ : state) benchmark::DoNotOptimize(cv::imread(path, cv::IMREAD_ANYDEPTH).data);
}

BENCHMARK(BM_Voxfuse_ReadDepthPng)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenCv_Imread16)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace voxfuse

BENCHMARK_MAIN();
