// The peer: Open3D 0.16 t::geometry::VoxelBlockGrid on the same 7-Scenes frames, voxel size, truncation
// (trunc_voxel_multiplier) and depth range, block resolution 8, blocks found with GetUniqueBlockCoordinates
// first as Open3D's own examples do. Updates, active voxels and memory are read from the grid after the last frame
// (untimed): every update adds weight 1 (no cap in Open3D's CPU kernel), so the weight sum is the update count,
// active voxels are those with weight > 0, memory is the allocated blocks' TSDF + weight storage plus their keys.
#include <open3d/Open3D.h>
#include <omp.h>

#include <benchmark/benchmark.h>

#include <cmath>

#include "bench_counters.hpp"
#include "bench_frames.hpp"

namespace voxfuse::bench {
namespace {

namespace o3c = open3d::core;
namespace o3g = open3d::t::geometry;

struct Open3dFrames {
  std::vector<o3g::Image> depth;       // uint16 millimetres
  std::vector<o3c::Tensor> extrinsic;  // T_camera_world, Float64 4x4
  o3c::Tensor intrinsic;
};

const Open3dFrames& Frames() {
  static const Open3dFrames frames = [] {
    Open3dFrames f;
    const DepthFrames& in = SevenScenesFrames();
    const PinholeCamera& c = in.camera;
    const double k[9] = {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1};
    f.intrinsic = o3c::Tensor(std::vector<double>(k, k + 9), {3, 3}, o3c::Float64);
    for (size_t i = 0; i < in.depth_m.size(); ++i) {
      std::vector<uint16_t> mm(in.depth_m[i].data.size());
      for (size_t j = 0; j < mm.size(); ++j) mm[j] = static_cast<uint16_t>(std::lround(in.depth_m[i].data[j] * 1000.0));
      f.depth.emplace_back(o3c::Tensor(mm, {in.depth_m[i].height, in.depth_m[i].width, 1}, o3c::UInt16));
      const Eigen::Matrix4d T_cw = in.T_world_camera[i].inverse().matrix();
      std::vector<double> e(16);
      for (int r = 0; r < 4; ++r)
        for (int col = 0; col < 4; ++col) e[r * 4 + col] = T_cw(r, col);
      f.extrinsic.emplace_back(e, o3c::SizeVector{4, 4}, o3c::Float64);
    }
    return f;
  }();
  return frames;
}

void BM_Open3D_Depth(benchmark::State& state) {
  const DepthFrames& in = SevenScenesFrames();
  if (in.depth_m.empty()) return state.SkipWithError("7-Scenes data missing");
  const Open3dFrames& f = Frames();
  const float voxel = static_cast<float>(state.range(0) / 1000.0);
  omp_set_num_threads(static_cast<int>(state.range(1)));
  size_t visited = 0, updates = 0, active = 0, memory = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto vbg = std::make_unique<o3g::VoxelBlockGrid>(
        std::vector<std::string>{"tsdf", "weight"}, std::vector<o3c::Dtype>{o3c::Float32, o3c::Float32},
        std::vector<o3c::SizeVector>{{1}, {1}}, voxel, 8, 40000, o3c::Device("CPU:0"));
    state.ResumeTiming();
    for (size_t i = 0; i < f.depth.size(); ++i) {
      const o3c::Tensor blocks =
          vbg->GetUniqueBlockCoordinates(f.depth[i], f.intrinsic, f.extrinsic[i], 1000.0f, kDepthMax_m, kTruncVoxels);
      vbg->Integrate(blocks, f.depth[i], f.intrinsic, f.extrinsic[i], 1000.0f, kDepthMax_m, kTruncVoxels);
      visited += static_cast<size_t>(blocks.GetLength()) * 512;
    }
    state.PauseTiming();
    o3c::HashMap hashmap = vbg->GetHashMap();
    o3c::Tensor indices;
    hashmap.GetActiveIndices(indices);
    const o3c::Tensor weight = vbg->GetAttribute("weight").IndexGet({indices.To(o3c::Int64)}).Contiguous();
    const float* w = weight.GetDataPtr<float>();
    double weight_sum = 0.0;
    active = 0;
    for (int64_t i = 0; i < weight.NumElements(); ++i) weight_sum += w[i], active += w[i] > 0.0f ? 1 : 0;
    updates += static_cast<size_t>(weight_sum);
    memory = static_cast<size_t>(hashmap.Size()) * (512 * 2 * sizeof(float) + 3 * sizeof(int32_t));
    vbg.reset();
    state.ResumeTiming();
  }
  omp_set_num_threads(omp_get_num_procs());
  const double n = static_cast<double>(state.iterations());
  state.counters["frames/s"] = benchmark::Counter(n * f.depth.size(), benchmark::Counter::kIsRate);
  SetFusionCounters(state, in.valid_pixels, updates, active, memory);
  state.counters["voxels_visited/s"] = benchmark::Counter(static_cast<double>(visited), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Open3D_Depth)
    ->ArgsProduct({{10, 20, 50, 100}, {1, 2}})
    ->ArgNames({"voxel_mm", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime()  // CPU column = all threads of the process: robust to other jobs on the machine
    ->MinTime(1.0);

}  // namespace
}  // namespace voxfuse::bench
