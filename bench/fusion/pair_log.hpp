// The real fast_gicp lidar pair as a log, exactly as ../shared/tools/pcd_pair_to_kitti.py builds it (without
// its numpy dependency): target 251370668.pcd at identity, source 251371071.pcd at relative.txt
// (T_target_source), alternating, the pair repeated `repeat` times.
#pragma once

#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>

#include <filesystem>
#include <vector>

namespace voxfuse::bench {

struct PairLog {
  std::vector<PointCloud> scans;  ///< sensor frame, finite points as stored
  std::vector<Pose> T_world_sensor;
};

inline PairLog ReadPairLog(const std::filesystem::path& pair_dir, int repeat) {
  PointCloud target = io::ReadPcd(pair_dir / "251370668.pcd").cloud;
  PointCloud source = io::ReadPcd(pair_dir / "251371071.pcd").cloud;
  target.T_cloud_sensor.reset(), source.T_cloud_sensor.reset();
  const Pose T_target_source = io::ReadPoseMatrix(pair_dir / "relative.txt");
  PairLog log;
  for (int i = 0; i < 2 * repeat; ++i) {
    log.scans.push_back(i % 2 == 0 ? target : source);
    log.T_world_sensor.push_back(i % 2 == 0 ? Pose::Identity() : T_target_source);
  }
  return log;
}

}  // namespace voxfuse::bench
