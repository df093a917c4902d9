// Reader speed, voxfuse vs PCL 1.13 on the same files (same process, page cache warm):
//   PCD binary_compressed (organised Kinect scene, 307200 points with NaNs), PCD binary (69088-point lidar scan),
//   PLY binary (258342 points), PLY ascii CRLF (Stanford bunny, 40256 points + range_grid).
// voxfuse returns double-precision points with NaNs dropped; PCL returns pcl::PointXYZ (float) keeping NaNs
// (organised) - each side does its library's natural job. Counter "points" is what each reader delivered.
// LAZ decoding (issue 18): points/s of LazReader against reading the uncompressed twin, on the LAZ/LAS pairs of
// laz_las_pairs (1065 points format 3 pointwise, 1000 points format 6 layered; one chunk each). The files are
// tiny, so each iteration decodes 64 copies, spread over the threads as independent chunks would be.
// Also: 16-bit depth PNG read (voxfuse ReadDepthPng = OpenCV decode + conversion to metres) vs bare cv::imread.
#include "bench_data.hpp"

#include <voxfuse/io/image_io.hpp>
#include <voxfuse/io/las.hpp>
#include <voxfuse/io/laz.hpp>
#include <voxfuse/io/point_cloud_io.hpp>

#include <benchmark/benchmark.h>
#include <omp.h>
#include <opencv2/imgcodecs.hpp>

#include <cstring>
#include <fstream>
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

const char* kLazPairs[] = {"laz_las_pairs/simple", "laz_las_pairs/1_4_w_evlr"};
constexpr int kCopies = 64;

// Decodes kCopies copies of the file on `threads` threads; `read` returns the points it delivered.
template <typename Read>
void DecodeCopies(benchmark::State& state, const std::string& extension, Read read) {
  const std::string relative = std::string(kLazPairs[state.range(0)]) + extension;
  if (!bench::HaveData(relative)) return state.SkipWithError("dataset missing");
  const auto path = bench::DataPath(relative);
  const int threads = static_cast<int>(state.range(1));
  size_t points = 0;
  for (auto _ : state) {
    size_t total = 0;
#pragma omp parallel for num_threads(threads) reduction(+ : total) schedule(dynamic, 1)
    for (int c = 0; c < kCopies; ++c) total += read(path);
    points = total;
  }
  state.counters["points/s"] =
      benchmark::Counter(static_cast<double>(points) * state.iterations(), benchmark::Counter::kIsRate);
  state.SetLabel(relative);
}

// LAZ -> uncompressed records (the decoder alone).
void BM_Voxfuse_LazRecords(benchmark::State& state) {
  DecodeCopies(state, ".laz", [](const std::filesystem::path& path) {
    io::LazReadConfig config;
    config.num_threads = 1;
    io::LazReader reader(path, config);
    std::string records;
    size_t n = 0;
    while (reader.Next(records)) n += records.size() / static_cast<size_t>(reader.header().record_length);
    return n;
  });
}
// The twin's records read from the LAS file (what the decoder replaces).
void BM_Peer_LazRecords(benchmark::State& state) {
  DecodeCopies(state, ".las", [](const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::string bytes(std::istreambuf_iterator<char>(in), {});
    benchmark::DoNotOptimize(bytes.data());
    std::uint32_t offset;
    std::uint16_t record;
    std::memcpy(&offset, bytes.data() + 96, 4);
    std::memcpy(&record, bytes.data() + 105, 2);
    return (bytes.size() - offset) / record;
  });
}
// The whole ReadLas (records -> LasCloud): .laz against .las.
void BM_Voxfuse_ReadLaz(benchmark::State& state) {
  DecodeCopies(state, ".laz", [](const std::filesystem::path& path) { return io::ReadLas(path).size(); });
}
void BM_Peer_ReadLaz(benchmark::State& state) {
  DecodeCopies(state, ".las", [](const std::filesystem::path& path) { return io::ReadLas(path).size(); });
}

#define VOXFUSE_LAZ_ARGS ArgsProduct({{0, 1}, {1, 2}})->ArgNames({"file", "threads"})->UseRealTime()
BENCHMARK(BM_Voxfuse_LazRecords)->VOXFUSE_LAZ_ARGS->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_LazRecords)->VOXFUSE_LAZ_ARGS->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Voxfuse_ReadLaz)->VOXFUSE_LAZ_ARGS->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_ReadLaz)->VOXFUSE_LAZ_ARGS->Unit(benchmark::kMillisecond);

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
