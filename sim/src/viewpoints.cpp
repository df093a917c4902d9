// Camera pose sets: planar grids (engine underside, model scanning) and a smooth loop inside the room.
#include <voxfuse/core/error.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <cmath>

namespace voxfuse::sim {
namespace {

// Optical frame (x right, y down, z forward) at `eye` looking at `target` with image up along world +z.
Pose LookAtZUp(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d y = -(Eigen::Vector3d::UnitZ() - z.z() * z).normalized();
  Pose T = Pose::Identity();
  T.linear().col(0) = y.cross(z);
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

}  // namespace

std::vector<Pose> ViewpointGrid(const Pose& T_world_plane, int rows, int cols, double spacing_m) {
  Require(rows >= 1 && cols >= 1, "ViewpointGrid: rows and cols must be >= 1");
  Require(spacing_m > 0.0 && std::isfinite(spacing_m), "ViewpointGrid: spacing_m must be positive");
  std::vector<Pose> poses;
  poses.reserve(static_cast<size_t>(rows) * cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const Eigen::Vector3d p_plane((c - 0.5 * (cols - 1)) * spacing_m, (r - 0.5 * (rows - 1)) * spacing_m, 0.0);
      Pose T = T_world_plane;  // camera axes = plane axes
      T.translation() = T_world_plane * p_plane;
      poses.push_back(T);
    }
  }
  return poses;
}

std::vector<Pose> RoomViewpoints(int count) {
  Require(count >= 1, "RoomViewpoints: count must be >= 1");
  // The eye moves along an ellipse (semi-axes 1.0 x 0.65 m) round the room centre, 0.027 rad per frame
  // (1.8 to 2.7 cm, at most ~2.3 degrees of rotation), bobbing in height, and looks across the room a little ahead of
  // the opposite point: the view always holds the far walls, the floor, a corner or furniture and the central objects.
  std::vector<Pose> poses;
  poses.reserve(count);
  for (int i = 0; i < count; ++i) {
    const double phi = 0.027 * i;
    const Eigen::Vector3d eye(1.0 * std::cos(phi), 0.65 * std::sin(phi), 1.3 + 0.08 * std::sin(2.0 * phi));
    const Eigen::Vector3d target(-1.2 * std::cos(phi + 0.7), -0.9 * std::sin(phi + 0.7),
                                 0.75 + 0.15 * std::sin(3.0 * phi));
    poses.push_back(LookAtZUp(eye, target));
  }
  return poses;
}

}  // namespace voxfuse::sim
