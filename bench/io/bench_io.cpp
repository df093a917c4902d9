// Reader speed, voxfuse vs PCL 1.13 on the same files (same process, page cache warm):
//   PCD binary_compressed (organised Kinect scene, 307200 points with NaNs), PCD binary (69088-point lidar scan),
//   PLY binary (258342 points), PLY ascii CRLF (Stanford bunny, 40256 points + range_grid).
// voxfuse returns double-precision points with NaNs dropped; PCL returns pcl::PointXYZ (float) keeping NaNs
// (organised) - each side does its library's natural job. Counter "points" is what each reader delivered.
// LAZ decoding (issue 18): points/s of LazReader against reading the uncompressed twin, on the LAZ/LAS pairs of
// laz_las_pairs (1065 points format 3 pointwise, 1000 points format 6 layered; one chunk each). Two setups:
//  - single file: each chunk repeated 48 times into one file (test/io/laz_test_files.hpp) that LazReader
//    decodes chunk-parallel (LazRecords, ReadLaz), against the twin's records repeated likewise;
//  - independent decodes: the real file decoded 48 times, `threads` readers at once (LazIndependent).
// Also: 16-bit depth PNG read (voxfuse ReadDepthPng = OpenCV decode + conversion to metres) vs bare cv::imread.
#include "bench_data.hpp"
#include "../../test/io/laz_test_files.hpp"

#include <voxfuse/io/image_io.hpp>
#include <voxfuse/io/las.hpp>
#include <voxfuse/io/laz.hpp>
#include <voxfuse/io/point_cloud_io.hpp>

#include <benchmark/benchmark.h>
#include <omp.h>
#include <opencv2/imgcodecs.hpp>

#include <cstring>
#include <fstream>
#include <map>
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
constexpr int kCopies = 48;

// The pair as 48-chunk files (the LAZ chunk repeated, chunk table re-encoded; the LAS records repeated), built
// once in the temp folder. Returns {laz, las}; empty when the data is missing.
std::pair<std::filesystem::path, std::filesystem::path> MultiChunkPair(int index) {
  static std::map<int, std::pair<std::filesystem::path, std::filesystem::path>> built;
  if (built.count(index)) return built[index];
  const std::string relative = kLazPairs[index];
  if (!bench::HaveData(relative + ".laz")) return {};
  const auto dir = std::filesystem::temp_directory_path() / "voxfuse_bench_laz";
  std::filesystem::create_directories(dir);
  auto read = [](const std::filesystem::path& f) {
    std::ifstream in(f, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string laz = read(bench::DataPath(relative + ".laz"));
  const std::string las = read(bench::DataPath(relative + ".las"));
  const auto laz_out = dir / (std::to_string(index) + ".laz");
  const auto las_out = dir / (std::to_string(index) + ".las");
  std::ofstream(laz_out, std::ios::binary) << test::RepeatLazChunk(laz, kCopies, false);
  // LAS: header and VLRs, the records repeated, the point count scaled (EVLRs dropped as in the LAZ).
  std::uint32_t offset, legacy;
  std::uint16_t record;
  std::memcpy(&offset, las.data() + 96, 4);
  std::memcpy(&record, las.data() + 105, 2);
  std::memcpy(&legacy, las.data() + 107, 4);
  std::uint64_t count = legacy;
  if (las[25] >= 4 && legacy == 0) std::memcpy(&count, las.data() + 247, 8);
  std::string head = las.substr(0, offset);
  const std::uint64_t total = count * kCopies;
  if (legacy != 0) {
    const auto total32 = static_cast<std::uint32_t>(total);
    std::memcpy(&head[107], &total32, 4);
  }
  if (las[25] >= 4) {
    std::memcpy(&head[247], &total, 8);
    std::memset(&head[235], 0, 12);
  }
  std::ofstream out(las_out, std::ios::binary);
  out << head;
  for (int c = 0; c < kCopies; ++c) out << las.substr(offset, count * record);
  return built[index] = {laz_out, las_out};
}

void SetRate(benchmark::State& state, size_t points) {
  state.counters["points/s"] =
      benchmark::Counter(static_cast<double>(points) * state.iterations(), benchmark::Counter::kIsRate);
  state.SetLabel(std::string(kLazPairs[state.range(0)]) + " x" + std::to_string(kCopies) + " chunks");
}

// LAZ -> uncompressed records: LazReader decoding the chunks on `threads` threads.
void BM_Voxfuse_LazRecords(benchmark::State& state) {
  const auto files = MultiChunkPair(static_cast<int>(state.range(0)));
  if (files.first.empty()) return state.SkipWithError("dataset missing");
  io::LazReadConfig config;
  config.num_threads = static_cast<int>(state.range(1));
  size_t points = 0;
  for (auto _ : state) {
    io::LazReader reader(files.first, config);
    std::string records;
    points = 0;
    while (reader.Next(records)) points += records.size() / static_cast<size_t>(reader.header().record_length);
  }
  SetRate(state, points);
}
// The same records read from the uncompressed twin (what the decoder replaces), through LasPointReader (the
// library's LAS record path: buffered reads of 64k records, bounds check).
void BM_Peer_LazRecords(benchmark::State& state) {
  const auto files = MultiChunkPair(static_cast<int>(state.range(0)));
  if (files.first.empty()) return state.SkipWithError("dataset missing");
  size_t points = 0;
  for (auto _ : state) {
    io::LasPointReader reader(files.second);
    std::string records;
    while (reader.NextRecords(records)) benchmark::DoNotOptimize(records.data());
    points = reader.points_read();
  }
  SetRate(state, points);
}

// N independent decodes across threads: the real single-chunk file decoded kCopies times, each decode on one
// thread with its own reader (as when a DEM tiles many LAZ files), `threads` decodes at once.
void IndependentRate(benchmark::State& state, bool compressed) {
  const std::string relative = kLazPairs[state.range(0)];
  if (!bench::HaveData(relative + ".laz")) return state.SkipWithError("dataset missing");
  const auto file = bench::DataPath(relative + (compressed ? ".laz" : ".las"));
  const int threads = static_cast<int>(state.range(1));
  size_t points = 0;
  for (auto _ : state) {
    size_t total = 0;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1) reduction(+ : total)
    for (int c = 0; c < kCopies; ++c) {
      io::LasStreamConfig config;
      config.num_threads = 1;
      io::LasPointReader reader(file, config);
      std::string records;
      while (reader.NextRecords(records)) benchmark::DoNotOptimize(records.data());
      total += reader.points_read();
    }
    points = total;
  }
  state.counters["points/s"] =
      benchmark::Counter(static_cast<double>(points) * state.iterations(), benchmark::Counter::kIsRate);
  state.SetLabel(relative + (compressed ? ".laz" : ".las") + " x" + std::to_string(kCopies) + " independent decodes");
}
void BM_Voxfuse_LazIndependent(benchmark::State& state) { IndependentRate(state, true); }
void BM_Peer_LasIndependent(benchmark::State& state) { IndependentRate(state, false); }

// The whole ReadLas (records -> LasCloud), .laz against .las; ReadLas decodes on OpenMP's default team.
void ReadLasRate(benchmark::State& state, bool compressed) {
  const auto files = MultiChunkPair(static_cast<int>(state.range(0)));
  if (files.first.empty()) return state.SkipWithError("dataset missing");
  const int saved = omp_get_max_threads();
  omp_set_num_threads(static_cast<int>(state.range(1)));
  size_t points = 0;
  for (auto _ : state) points = io::ReadLas(compressed ? files.first : files.second).size();
  omp_set_num_threads(saved);
  SetRate(state, points);
}
void BM_Voxfuse_ReadLaz(benchmark::State& state) { ReadLasRate(state, true); }
void BM_Peer_ReadLaz(benchmark::State& state) { ReadLasRate(state, false); }

#define VOXFUSE_LAZ_ARGS ArgsProduct({{0, 1}, {1, 2}})->ArgNames({"file", "threads"})->UseRealTime()
BENCHMARK(BM_Voxfuse_LazRecords)->VOXFUSE_LAZ_ARGS->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_LazRecords)->VOXFUSE_LAZ_ARGS->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Voxfuse_ReadLaz)->VOXFUSE_LAZ_ARGS->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_ReadLaz)->VOXFUSE_LAZ_ARGS->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Voxfuse_LazIndependent)->VOXFUSE_LAZ_ARGS->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_LasIndependent)->VOXFUSE_LAZ_ARGS->Unit(benchmark::kMillisecond);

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
