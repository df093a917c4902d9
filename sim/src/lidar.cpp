// Virtual spinning lidar: beams x azimuth steps of exact ray casts with Gaussian range noise.
#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>
#include <voxfuse/sim/sensors.hpp>

#include "random.hpp"

#include <cmath>

namespace voxfuse::sim {

PointCloud ScanLidar(const Scene& scene, const LidarConfig& config, const Pose& T_world_sensor,
                     std::uint32_t frame_index) {
  Require(config.beams >= 1 && config.azimuth_steps >= 1, "LidarConfig: beams and azimuth_steps must be >= 1");
  Require(config.min_elevation_deg <= config.max_elevation_deg && config.min_elevation_deg >= -90.0 &&
              config.max_elevation_deg <= 90.0,
          "LidarConfig: need -90 <= min_elevation_deg <= max_elevation_deg <= 90");
  Require(config.min_range_m >= 0.0 && config.max_range_m > config.min_range_m,
          "LidarConfig: need 0 <= min_range_m < max_range_m");
  Require(config.noise_sigma_m >= 0.0, "LidarConfig.noise_sigma_m must be >= 0");
  const Eigen::Vector3d origin = T_world_sensor.translation();
  const Eigen::Matrix3d R = T_world_sensor.linear();
  std::vector<std::vector<Eigen::Vector3d>> rows(config.beams);  // per beam, merged in beam order
#pragma omp parallel for num_threads(ThreadCount(config.num_threads)) schedule(dynamic, 1)
  for (int b = 0; b < config.beams; ++b) {
    auto rng = detail::RowGenerator(config.seed, frame_index, static_cast<std::uint32_t>(b));
    std::normal_distribution<double> normal(0.0, 1.0);
    const double el_deg =
        config.beams == 1
            ? config.min_elevation_deg
            : config.min_elevation_deg + (config.max_elevation_deg - config.min_elevation_deg) * b / (config.beams - 1);
    const double el = el_deg * M_PI / 180.0;
    rows[b].reserve(config.azimuth_steps);
    for (int a = 0; a < config.azimuth_steps; ++a) {
      const double az = 2.0 * M_PI * a / config.azimuth_steps;
      const Eigen::Vector3d dir_sensor(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const double t = scene.Intersect(origin, R * dir_sensor, config.max_range_m);
      const double noise = config.noise_sigma_m > 0.0 ? config.noise_sigma_m * normal(rng) : 0.0;
      if (t < config.min_range_m || t <= 0.0) continue;
      const double range = t + noise;
      if (range > 0.0) rows[b].push_back(range * dir_sensor);
    }
  }
  PointCloud cloud;
  for (const auto& row : rows) cloud.points.insert(cloud.points.end(), row.begin(), row.end());
  cloud.T_cloud_sensor = Pose::Identity();
  return cloud;
}

}  // namespace voxfuse::sim
