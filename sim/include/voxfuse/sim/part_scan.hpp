// Virtual scans of a part: a scene in its own frame rendered by the virtual depth camera from viewpoints
// around it and merged into one cloud with exact normals (the model DetectPart searches for).
#pragma once

#include <voxfuse/sim/scene.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <vector>

namespace voxfuse::sim {

struct VirtualScanConfig {
  DepthCameraConfig camera;  ///< the virtual depth camera (set noise_sigma_at_1m_m = 0 for an exact scan)
  /// Camera poses in the part frame; empty = ViewpointsAround(part bounds) with the defaults below.
  std::vector<Pose> T_part_cameras;
  double view_distance_m = 0.8;  ///< default viewpoints: distance from the bounds centre [m], > 0
  /// Default viewpoints: directions from the part to the camera (any non-zero length); empty = 14 directions
  /// (the 6 axis directions and the 8 cube diagonals), seeing every side of a convex part.
  std::vector<Eigen::Vector3d> view_directions;
};

/// Unit-free directions (part to camera) from below and around, never from above: 8 azimuths at 45 degrees
/// below and nearly level, plus straight down. A part seen by cameras under it (the engine's oil filters) is
/// scanned this way so that its hidden faces stay out of its descriptors.
std::vector<Eigen::Vector3d> ViewDirectionsFromBelow();

/// Cameras (optical frames) at `distance_m` from the centre of `bounds` along each direction, looking at the
/// centre. @throw voxfuse::Error when distance_m is not positive or a direction is zero.
std::vector<Pose> ViewpointsAround(const Eigen::AlignedBox3d& bounds, double distance_m,
                                   const std::vector<Eigen::Vector3d>& directions);

/// Renders the part (a scene in its own frame, e.g. MakeOilFilterTriplet()) with RenderDepth from every camera
/// (view v uses frame index v), back-projects every depth pixel into the part frame and merges them (no thinning);
/// normals are the exact outward gradient of the scene's signed distance. The cloud is in the part frame, so a detected
/// T_scene_model is T_scene_part. @throw voxfuse::Error when no view sees the part.
PointCloud VirtualScan(const Scene& part, const VirtualScanConfig& config = {});

}  // namespace voxfuse::sim
