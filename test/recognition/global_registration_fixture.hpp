// Shared by the global-registration test and benchmark: the real pairs with their ground truth and settings.
#pragma once

#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/recognition/global_registration.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace voxfuse::test {

/// T_world_scan of a bunny scan from bun.conf ("bmesh file tx ty tz q0 q1 q2 q3"): per SOURCE.md,
/// q = (qx, qy, qz, qw) = (q0, q1, q2, q3) and p_world = R(q)^T p_scan + t.
inline Pose BunnyPose(const std::string& conf_path, const std::string& file) {
  std::ifstream in(conf_path);
  for (std::string line; std::getline(in, line);) {
    std::istringstream ss(line);
    std::string tag, name;
    double tx, ty, tz, q0, q1, q2, q3;
    if (ss >> tag >> name >> tx >> ty >> tz >> q0 >> q1 >> q2 >> q3 && tag == "bmesh" && name == file) {
      Pose T = Pose::Identity();
      T.linear() = Eigen::Quaterniond(q3, q0, q1, q2).normalized().toRotationMatrix().transpose();
      T.translation() = Eigen::Vector3d(tx, ty, tz);
      return T;
    }
  }
  throw std::runtime_error(conf_path + ": no bmesh line for " + file);
}

/// The 4x4 of block "i j n" of a 3DMatch gt.log: maps cloud_bin_j points into cloud_bin_i's frame.
inline Pose GtLogPose(const std::string& log_path, int i, int j) {
  std::ifstream in(log_path);
  int a, b, n;
  while (in >> a >> b >> n) {
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) in >> M(r, c);
    if (a == i && b == j) return Pose(M);
  }
  throw std::runtime_error(log_path + ": no pair " + std::to_string(i) + " " + std::to_string(j));
}

/// Bunny scans (0.5 mm raw spacing, 15 cm object): 2 mm voxels, keypoints every 5 mm, SHOT radius 2.5 cm.
inline recognition::GlobalRegistrationConfig BunnyGlobalConfig() {
  recognition::GlobalRegistrationConfig c;
  c.voxel_m = 0.002;
  c.normals.radius_m = 0.005;
  c.keypoints.uniform.voxel_size_m = 0.005;
  c.shot.support_radius_m = 0.025;
  c.ransac.inlier_threshold_m = 0.004;
  c.ransac.max_iterations = 20000;
  c.icp.max_correspondence_distance_m = 0.01;
  c.icp.final_correspondence_distance_m = 0.002;
  return c;
}

/// 3DMatch fragments (room scale, ~6 mm spacing): 2.5 cm voxels, keypoints every 5 cm, SHOT radius 25 cm.
inline recognition::GlobalRegistrationConfig KitchenGlobalConfig() {
  recognition::GlobalRegistrationConfig c;
  c.voxel_m = 0.025;
  c.normals.radius_m = 0.06;
  c.keypoints.uniform.voxel_size_m = 0.05;
  c.shot.support_radius_m = 0.25;
  c.ransac.inlier_threshold_m = 0.05;
  c.ransac.max_iterations = 50000;
  c.icp.max_correspondence_distance_m = 0.1;
  c.icp.final_correspondence_distance_m = 0.025;
  return c;
}

inline double RotationErrorDeg(const Pose& a, const Pose& b) {
  const double c = std::clamp(((a.linear().transpose() * b.linear()).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

}  // namespace voxfuse::test
