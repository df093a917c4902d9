// Core KdTree against PCL 1.13's KdTreeFLANN on the queries ICP makes: the real lidar pair (points within 1.5 m of
// the sensor removed, 0.1 m voxel centroids, ~16k points per scan), target scan in the tree, source scan moved by
// relative.txt as queries. Nearest = one bounded nearest neighbour (0.25 m, ICP's final stage; PCL: Knn/1), Knn16
// = the 16 nearest (the PCA normal neighbourhood; PCL: Knn/16), Build = constructing the tree. Single-threaded;
// per-query time is Time / queries.
#include <bench_data.hpp>

#include <voxfuse/core/kdtree.hpp>
#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>
#include <voxfuse/registration/cloud_prep.hpp>

#include <benchmark/benchmark.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

namespace {

using namespace voxfuse;

constexpr double kBoundM = 0.25;

struct Clouds {
  bool ok = false;
  std::vector<Eigen::Vector3d> target, queries;
  pcl::PointCloud<pcl::PointXYZ>::Ptr pcl_target{new pcl::PointCloud<pcl::PointXYZ>};

  static PointCloud Prepare(const PointCloud& in) {
    PointCloud cropped;
    const Eigen::Vector3d sensor =
        in.T_cloud_sensor ? Eigen::Vector3d(in.T_cloud_sensor->translation()) : Eigen::Vector3d::Zero();
    for (const auto& p : in.points)
      if ((p - sensor).norm() >= 1.5) cropped.points.push_back(p);
    return VoxelDownsample(cropped, 0.1);
  }
  Clouds() {
    if (!bench::HaveData("lidar_pair_fast_gicp/relative.txt")) return;
    target = Prepare(io::ReadPointCloud(bench::DataPath("lidar_pair_fast_gicp/251370668.pcd"))).points;
    const PointCloud source = Prepare(io::ReadPointCloud(bench::DataPath("lidar_pair_fast_gicp/251371071.pcd")));
    const Pose T = io::ReadPoseMatrix(bench::DataPath("lidar_pair_fast_gicp/relative.txt"));
    for (const auto& p : source.points) queries.push_back(T * p);
    for (const auto& p : target)
      pcl_target->push_back(
          pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())));
    ok = true;
  }
  static const Clouds& Get() {
    static const Clouds clouds;
    return clouds;
  }
};

void Finish(benchmark::State& state, size_t found) {
  const Clouds& c = Clouds::Get();
  state.counters["queries"] = static_cast<double>(c.queries.size());
  state.counters["found"] = static_cast<double>(found);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * c.queries.size()));
}

void BM_VoxfuseBuild(benchmark::State& state) {
  const Clouds& c = Clouds::Get();
  if (!c.ok) return state.SkipWithError("lidar_pair_fast_gicp missing");
  for (auto _ : state) {
    KdTree tree(c.target);
    benchmark::DoNotOptimize(tree.size());
  }
}
void BM_PclBuild(benchmark::State& state) {
  const Clouds& c = Clouds::Get();
  if (!c.ok) return state.SkipWithError("lidar_pair_fast_gicp missing");
  for (auto _ : state) {
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    tree.setInputCloud(c.pcl_target);
    benchmark::DoNotOptimize(tree.getInputCloud());
  }
}

void BM_VoxfuseNearest(benchmark::State& state) {
  const Clouds& c = Clouds::Get();
  if (!c.ok) return state.SkipWithError("lidar_pair_fast_gicp missing");
  const KdTree tree(c.target);
  size_t found = 0;
  for (auto _ : state) {
    found = 0;
    for (const auto& q : c.queries) found += tree.Nearest(q, kBoundM, nullptr) >= 0;
  }
  Finish(state, found);
}
void BM_VoxfuseKnn16(benchmark::State& state) {
  const Clouds& c = Clouds::Get();
  if (!c.ok) return state.SkipWithError("lidar_pair_fast_gicp missing");
  const KdTree tree(c.target);
  std::vector<int> idx;
  std::vector<double> d2;
  size_t found = 0;
  for (auto _ : state) {
    found = 0;
    for (const auto& q : c.queries) {
      tree.Knn(q, 16, idx, d2);
      found += idx.size();
    }
  }
  Finish(state, found);
}
/// PCL's k nearest; k = 1 counts only neighbours within the bound, as voxfuse's bounded Nearest finds them.
void BM_PclKnn(benchmark::State& state) {
  const Clouds& c = Clouds::Get();
  if (!c.ok) return state.SkipWithError("lidar_pair_fast_gicp missing");
  const int k = static_cast<int>(state.range(0));
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(c.pcl_target);
  std::vector<int> idx(k);
  std::vector<float> d2(k);
  size_t found = 0;
  for (auto _ : state) {
    found = 0;
    for (const auto& q : c.queries) {
      const pcl::PointXYZ p(static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()));
      const int n = tree.nearestKSearch(p, k, idx, d2);
      found += k == 1 ? static_cast<size_t>(n > 0 && d2[0] <= kBoundM * kBoundM) : static_cast<size_t>(n);
    }
  }
  Finish(state, found);
}

BENCHMARK(BM_VoxfuseBuild)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PclBuild)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VoxfuseNearest)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PclKnn)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VoxfuseKnn16)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PclKnn)->Arg(16)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
