// VirtualScan: depth views of a part around it, back-projected into the part frame, exact SDF normals.
#include <voxfuse/sim/part_scan.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/raycast.hpp>

#include <cmath>

namespace voxfuse::sim {

std::vector<Eigen::Vector3d> ViewDirectionsFromBelow() {
  std::vector<Eigen::Vector3d> dirs;
  for (int a = 0; a < 8; ++a) {
    const double az = a * M_PI / 4.0;
    dirs.emplace_back(std::cos(az), std::sin(az), -1.0);  // 45 degrees below
    dirs.emplace_back(std::cos(az), std::sin(az), -0.2);  // nearly level
  }
  dirs.emplace_back(0.0, 0.0, -1.0);
  return dirs;
}

std::vector<Pose> ViewpointsAround(const Eigen::AlignedBox3d& bounds, double distance_m,
                                   const std::vector<Eigen::Vector3d>& directions) {
  Require(distance_m > 0.0, "ViewpointsAround: distance_m must be positive");
  const Eigen::Vector3d centre = bounds.center();
  std::vector<Pose> poses;
  for (const auto& d : directions) {
    Require(d.norm() > 0.0, "ViewpointsAround: zero view direction");
    const Eigen::Vector3d dir = d.normalized();
    // Any up vector not parallel to the view direction.
    const Eigen::Vector3d up = std::abs(dir.z()) > 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
    poses.push_back(LookAt(centre + distance_m * dir, centre, up));
  }
  return poses;
}

PointCloud VirtualScan(const Scene& part, const VirtualScanConfig& config) {
  std::vector<Pose> cameras = config.T_part_cameras;
  if (cameras.empty()) {
    std::vector<Eigen::Vector3d> dirs = config.view_directions;
    if (dirs.empty()) {
      for (int axis = 0; axis < 3; ++axis)
        for (int sign : {-1, 1}) dirs.push_back(sign * Eigen::Vector3d::Unit(axis));
      for (int sx : {-1, 1})
        for (int sy : {-1, 1})
          for (int sz : {-1, 1}) dirs.emplace_back(sx, sy, sz);
    }
    cameras = ViewpointsAround(part.Bounds(), config.view_distance_m, dirs);
  }
  const PinholeCamera& cam = config.camera.camera;
  PointCloud cloud;
  for (size_t v = 0; v < cameras.size(); ++v) {
    const DepthImage depth = RenderDepth(part, config.camera, cameras[v], static_cast<std::uint32_t>(v));
    for (int y = 0; y < depth.height; ++y)
      for (int x = 0; x < depth.width; ++x) {
        const float z = depth(x, y);
        if (!(z > 0.0f) || !std::isfinite(z)) continue;
        cloud.points.push_back(cameras[v] * (cam.RayDirection(x, y) * static_cast<double>(z)));
      }
  }
  Require(!cloud.empty(), "VirtualScan: no camera sees the part");
  // Outward normal = gradient of the exact signed distance (central differences).
  const double h = 1e-5;
  cloud.normals.resize(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    Eigen::Vector3d g;
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(a);
      g[a] = part.SignedDistance(cloud.points[i] + e) - part.SignedDistance(cloud.points[i] - e);
    }
    cloud.normals[i] = g.norm() > 0.0 ? Eigen::Vector3d(g.normalized()) : Eigen::Vector3d::UnitZ();
  }
  return cloud;
}

}  // namespace voxfuse::sim
