// Virtual sensors that render a Scene: a pinhole depth camera and a spinning lidar.
#pragma once

#include <voxfuse/sim/scene.hpp>

namespace voxfuse::sim {

struct DepthCameraConfig {
  PinholeCamera camera;                  ///< 640x480, f = 525 px by default
  double min_range_m = 0.3;
  double max_range_m = 5.0;
  double noise_sigma_at_1m_m = 0.0015;   ///< Kinect-like: sigma(z) = noise_sigma_at_1m * z^2 [m]; 0 = exact
  std::uint32_t seed = 0;                ///< noise seed (mixed with the frame index)
  int num_threads = 0;                   ///< 0 = OpenMP default
};

/// Depth image (z in metres, 0 = no return) of `scene` from T_world_camera.
DepthImage RenderDepth(const Scene& scene, const DepthCameraConfig& config, const Pose& T_world_camera,
                       std::uint32_t frame_index = 0);

struct LidarConfig {
  int beams = 64;                  ///< vertical channels
  int azimuth_steps = 2048;        ///< per revolution
  double min_elevation_deg = -24.9;
  double max_elevation_deg = 2.0;
  double min_range_m = 0.5;
  double max_range_m = 100.0;
  double noise_sigma_m = 0.01;     ///< Gaussian range noise; 0 = exact
  std::uint32_t seed = 0;
  int num_threads = 0;
};

/// Points in the sensor frame (x forward, z up) of one revolution from T_world_sensor; misses are dropped.
PointCloud ScanLidar(const Scene& scene, const LidarConfig& config, const Pose& T_world_sensor,
                     std::uint32_t frame_index = 0);

/// rows x cols camera poses on a plane: the plane's frame is T_world_plane (its z axis is the viewing
/// direction of every camera), centred on its origin, spacing_m apart.
std::vector<Pose> ViewpointGrid(const Pose& T_world_plane, int rows, int cols, double spacing_m);

/// Viewpoints for the engine scene: a grid under the engine looking up (+z).
std::vector<Pose> EngineViewpoints(int rows = 3, int cols = 3, double spacing_m = 0.25);

/// Interior viewpoints of the room scene (a slow loop with small steps, suitable for tracking).
std::vector<Pose> RoomViewpoints(int count = 30);

}  // namespace voxfuse::sim
