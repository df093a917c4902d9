#include "bench_frames.hpp"

#include <voxfuse/io/depth_log.hpp>
#include <voxfuse/sim/scene.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <bench_data.hpp>
#include <benchmark/benchmark.h>

#include "pair_log.hpp"

namespace voxfuse::bench {
namespace {

// Drops points outside [kScanMinRange_m, kScanMaxRange_m] and keeps the world-frame copy VDBFusion takes.
void AddScan(Scans& s, const PointCloud& scan, const Pose& T_world_sensor) {
  PointCloud kept;
  std::vector<Eigen::Vector3d> world;
  for (const Eigen::Vector3d& p : scan.points) {
    const double r = p.norm();
    if (!(r >= kScanMinRange_m && r <= kScanMaxRange_m)) continue;
    kept.points.push_back(p);
    world.push_back(T_world_sensor * p);
  }
  s.points += kept.points.size();
  s.points_sensor.push_back(std::move(kept));
  s.points_world.push_back(std::move(world));
  s.T_world_sensor.push_back(T_world_sensor);
}

}  // namespace

const DepthFrames& SevenScenesFrames() {
  static const DepthFrames frames = [] {
    DepthFrames f;
    if (!HaveData("sevenscenes_tsdf_fusion")) return f;
    const io::DepthLog log = io::ReadDepthLog(DataPath("sevenscenes_tsdf_fusion"));
    f.camera = log.camera;
    for (size_t i = 0; i < log.frames.size(); ++i) {
      if (!log.frames[i].T_world_camera) continue;
      f.depth_m.push_back(io::LoadDepthFrame(log, i));
      f.T_world_camera.push_back(*log.frames[i].T_world_camera);
      for (float d : f.depth_m.back().data) f.valid_pixels += (d > 0.0f && d <= kDepthMax_m) ? 1 : 0;
    }
    return f;
  }();
  return frames;
}

const Scans& PairLogScans() {
  static const Scans scans = [] {
    Scans s;
    s.name = "pair log";
    if (!HaveData("lidar_pair_fast_gicp")) return s;
    const PairLog log = ReadPairLog(DataPath("lidar_pair_fast_gicp"), 10);
    for (size_t i = 0; i < log.scans.size(); ++i) AddScan(s, log.scans[i], log.T_world_sensor[i]);
    return s;
  }();
  return scans;
}

const Scans& TerrainScans() {
  static const Scans scans = [] {
    Scans s;
    s.name = "terrain";
    const sim::Scene terrain = sim::MakeTerrainScene(5);
    sim::LidarConfig lidar;
    for (int i = 0; i < 4; ++i) {
      const double x = -2.0 + 1.0 * i, y = 0.3 * i;
      Pose T = Pose::Identity();
      T.linear() = Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      T.translation() = Eigen::Vector3d(x, y, sim::TerrainHeight(terrain, x, y) + 1.8);
      AddScan(s, sim::ScanLidar(terrain, lidar, T, static_cast<std::uint32_t>(i)), T);
    }
    return s;
  }();
  return scans;
}

}  // namespace voxfuse::bench

BENCHMARK_MAIN();
