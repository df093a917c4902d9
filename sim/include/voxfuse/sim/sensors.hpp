// Virtual sensors that render a Scene: a pinhole depth camera and a spinning lidar.
#pragma once

#include <voxfuse/sim/scene.hpp>

namespace voxfuse::sim {

struct DepthCameraConfig {
  PinholeCamera camera;  ///< 640x480, f = 525 px by default
  double min_range_m = 0.3;
  double max_range_m = 5.0;
  double noise_sigma_at_1m_m = 0.0015;  ///< Kinect-like: sigma(z) = noise_sigma_at_1m * z^2 [m]; 0 = exact
  std::uint32_t seed = 0;               ///< noise seed (mixed with the frame index)
  int num_threads = 0;                  ///< 0 = OpenMP default
};

/// Depth image (z in metres, 0 = no return) of `scene` from T_world_camera (optical frame: x right, y down,
/// z forward). Pixels whose exact depth is outside [min_range_m, max_range_m] or that miss are 0; others get
/// z + N(0, (noise_sigma_at_1m_m z^2)^2). Deterministic for (seed, frame_index), whatever the thread count.
/// @throw voxfuse::Error on an invalid config.
DepthImage RenderDepth(const Scene& scene, const DepthCameraConfig& config, const Pose& T_world_camera,
                       std::uint32_t frame_index = 0);

struct LidarConfig {
  int beams = 64;            ///< vertical channels
  int azimuth_steps = 2048;  ///< per revolution
  double min_elevation_deg = -24.9;
  double max_elevation_deg = 2.0;
  double min_range_m = 0.5;
  double max_range_m = 100.0;
  double noise_sigma_m = 0.01;  ///< Gaussian range noise; 0 = exact
  std::uint32_t seed = 0;
  int num_threads = 0;
};

/// Points in the sensor frame (x forward, z up) of one revolution from T_world_sensor; beam b has elevation
/// min + (max - min) b / (beams - 1), step a azimuth 2 pi a / azimuth_steps (counter-clockwise from x); points
/// are beam-major. Misses and exact ranges outside [min_range_m, max_range_m] are dropped; the rest get
/// N(0, noise_sigma_m^2) range noise along the beam. T_cloud_sensor = identity. Deterministic like RenderDepth.
PointCloud ScanLidar(const Scene& scene, const LidarConfig& config, const Pose& T_world_sensor,
                     std::uint32_t frame_index = 0);

/// rows x cols camera poses on a plane: the plane's frame is T_world_plane (its z axis is the viewing
/// direction of every camera, camera x = plane x), centred on its origin, spacing_m apart; row-major, columns
/// along plane x, rows along plane y. @throw voxfuse::Error when rows or cols < 1 or spacing_m <= 0.
std::vector<Pose> ViewpointGrid(const Pose& T_world_plane, int rows, int cols, double spacing_m);

/// Viewpoints for the engine scene: a grid under the engine looking up (+z): ViewpointGrid on the plane
/// z = -0.35 m centred below the part's nominal position (x, y) = (-0.02, 0), camera x = world x, camera
/// z = world z. The filters are 0.55-0.8 m above the cameras over the whole randomisation range.
std::vector<Pose> EngineViewpoints(int rows = 3, int cols = 3, double spacing_m = 0.25);

/// Interior viewpoints of the room scene: the eye circles an ellipse (1.0 x 0.65 m) at 1.2-1.4 m height,
/// 1.8-2.7 cm and at most ~2.3 degrees per frame (a full loop is ~233 frames; more frames repeat it), looking
/// across the room at the far walls, floor, furniture and the central pedestal. Optical frames, image up ~ +z.
std::vector<Pose> RoomViewpoints(int count = 30);

}  // namespace voxfuse::sim
