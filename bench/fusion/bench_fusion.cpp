#include "bench_frames.hpp"

#include <voxfuse/io/depth_log.hpp>
#include <voxfuse/sim/scene.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <bench_data.hpp>
#include <benchmark/benchmark.h>

namespace voxfuse::bench {

const DepthFrames& SevenScenesFrames() {
  static const DepthFrames frames = [] {
    DepthFrames f;
    if (!HaveData("sevenscenes_tsdf_fusion")) return f;
    const io::DepthLog log = io::ReadDepthLog(DataPath("sevenscenes_tsdf_fusion"));
    f.camera = log.camera;
    for (size_t i = 0; i < log.frames.size() && f.depth_m.size() < 30; ++i) {
      if (!log.frames[i].T_world_camera) continue;
      f.depth_m.push_back(io::LoadDepthFrame(log, i));
      f.T_world_camera.push_back(*log.frames[i].T_world_camera);
      for (float d : f.depth_m.back().data) f.valid_pixels += (d > 0.0f && d <= kDepthMax_m) ? 1 : 0;
    }
    return f;
  }();
  return frames;
}

const Scans& TerrainScans() {
  static const Scans scans = [] {
    Scans s;
    const sim::Scene terrain = sim::MakeTerrainScene(5);
    sim::LidarConfig lidar;
    for (int i = 0; i < 4; ++i) {
      const double x = -2.0 + 1.0 * i, y = 0.3 * i;
      Pose T = Pose::Identity();
      T.linear() = Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      T.translation() = Eigen::Vector3d(x, y, sim::TerrainHeight(terrain, x, y) + 1.8);
      s.points_sensor.push_back(sim::ScanLidar(terrain, lidar, T, static_cast<std::uint32_t>(i)));
      s.T_world_sensor.push_back(T);
      s.points += s.points_sensor.back().size();
    }
    return s;
  }();
  return scans;
}

}  // namespace voxfuse::bench

BENCHMARK_MAIN();
