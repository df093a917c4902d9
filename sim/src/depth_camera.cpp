// Virtual depth camera: exact ray casting of a Scene plus Kinect-like depth noise.
#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>
#include <voxfuse/sim/sensors.hpp>

#include "random.hpp"

#include <cmath>

namespace voxfuse::sim {

DepthImage RenderDepth(const Scene& scene, const DepthCameraConfig& config, const Pose& T_world_camera,
                       std::uint32_t frame_index) {
  const PinholeCamera& cam = config.camera;
  Require(cam.width > 0 && cam.height > 0, "DepthCameraConfig.camera: width and height must be positive");
  Require(cam.fx > 0.0 && cam.fy > 0.0, "DepthCameraConfig.camera: focal lengths must be positive");
  Require(config.min_range_m >= 0.0 && config.max_range_m > config.min_range_m,
          "DepthCameraConfig: need 0 <= min_range_m < max_range_m");
  Require(config.noise_sigma_at_1m_m >= 0.0, "DepthCameraConfig.noise_sigma_at_1m_m must be >= 0");
  DepthImage depth(cam.width, cam.height, 0.0f);
  const Eigen::Vector3d origin = T_world_camera.translation();
  const Eigen::Matrix3d R = T_world_camera.linear();
  const bool noisy = config.noise_sigma_at_1m_m > 0.0;
#pragma omp parallel for num_threads(ThreadCount(config.num_threads)) schedule(dynamic, 4)
  for (int v = 0; v < cam.height; ++v) {
    // One stream per row: the image does not depend on the thread count or the schedule.
    auto rng = detail::RowGenerator(config.seed, frame_index, static_cast<std::uint32_t>(v));
    std::normal_distribution<double> normal;
    for (int u = 0; u < cam.width; ++u) {
      const Eigen::Vector3d ray = cam.RayDirection(u, v);  // z = 1, so depth = t / |ray|
      const double norm = ray.norm();
      const double t = scene.Intersect(origin, R * (ray / norm), config.max_range_m * norm);
      const double noise = noisy ? normal(rng) : 0.0;  // drawn for every pixel: keeps streams aligned
      if (t <= 0.0) continue;
      const double z = t / norm;
      if (z < config.min_range_m || z > config.max_range_m) continue;
      const double z_noisy = z + noise * config.noise_sigma_at_1m_m * z * z;
      if (z_noisy > 0.0) depth(u, v) = static_cast<float>(z_noisy);
    }
  }
  return depth;
}

}  // namespace voxfuse::sim
