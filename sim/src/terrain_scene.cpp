// Terrain scene: rolling height field, partly buried rocks and a straight wall.
#include <voxfuse/core/error.hpp>
#include <voxfuse/sim/shapes.hpp>

#include <algorithm>
#include <cmath>
#include <random>

namespace voxfuse::sim {

Scene MakeTerrainScene(std::uint32_t seed, const TerrainSceneConfig& config) {
  Require(config.size_m >= 10.0 && std::isfinite(config.size_m), "TerrainSceneConfig.size_m must be >= 10");
  const double half = 0.5 * config.size_m;
  Require(std::abs(config.wall_x_m) <= half - 1.0, "TerrainSceneConfig.wall_x_m must lie 1 m inside the terrain");
  Require(config.wall_height_m > 0.0 && config.wall_height_m <= 10.0,
          "TerrainSceneConfig.wall_height_m must be in (0, 10]");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  auto range = [&](double lo, double hi) { return lo + (hi - lo) * uni(rng); };

  // Long gentle swells plus shorter ripples (slopes up to ~0.3), and a few hills and hollows.
  std::vector<HeightField::Wave> waves;
  for (int k = 0; k < 5; ++k) {
    const bool swell = k < 3;
    const double wavelength = swell ? range(18.0, 35.0) : range(5.0, 9.0);
    const double amplitude = swell ? range(0.25, 0.6) : range(0.04, 0.1);
    const double heading = range(0.0, 2.0 * M_PI);
    waves.push_back({amplitude, 2.0 * M_PI / wavelength * Eigen::Vector2d(std::cos(heading), std::sin(heading)),
                     range(0.0, 2.0 * M_PI)});
  }
  std::vector<HeightField::Bump> bumps;
  for (int k = 0; k < 4; ++k) {
    bumps.push_back({range(-0.8, 1.2), Eigen::Vector2d(range(-half, half), range(-half, half)), range(3.0, 6.0)});
  }
  auto ground = std::make_shared<HeightField>(half, 0.0, std::move(waves), std::move(bumps));
  Scene scene;
  scene.Add(ground);

  // Rocks: partly buried spheres, away from the origin (sensor start) and the wall.
  for (int placed = 0, tries = 0; placed < 7 && tries < 1000; ++tries) {
    const Eigen::Vector2d c(range(-half + 2.0, half - 2.0), range(-half + 2.0, half - 2.0));
    if (c.norm() < 4.0 || std::abs(c.x() - config.wall_x_m) < 2.5) continue;
    const double r = range(0.3, 0.8);
    const double z = ground->Height(c.x(), c.y()) + r * range(-0.2, 0.5);  // buried 0.5 r to 1.2 r deep
    scene.Add(std::make_shared<Sphere>(Eigen::Vector3d(c.x(), c.y(), z), r));
    ++placed;
  }

  // The wall: 0.3 m thick, along y over 60 % of the extent; its flat top is wall_height_m above the
  // highest ground point under its footprint, its foot is buried below the lowest.
  const double wall_half_len = 0.3 * config.size_m, wall_half_thick = 0.15;
  double g_min = ground->MaxHeight(), g_max = ground->MinHeight();
  for (double y = -wall_half_len; y <= wall_half_len; y += 0.05) {
    for (double dx : {-wall_half_thick, 0.0, wall_half_thick}) {
      const double g = ground->Height(config.wall_x_m + dx, y);
      g_min = std::min(g_min, g);
      g_max = std::max(g_max, g);
    }
  }
  const double top = g_max + config.wall_height_m, foot = g_min - 0.5;
  Pose T_world_wall = Pose::Identity();
  T_world_wall.translation() = Eigen::Vector3d(config.wall_x_m, 0.0, 0.5 * (top + foot));
  scene.Add(std::make_shared<Box>(T_world_wall, Eigen::Vector3d(wall_half_thick, wall_half_len, 0.5 * (top - foot))));
  return scene;
}

double TerrainHeight(const Scene& terrain, double x, double y) {
  // A ray straight down from above the scene: every shape's intersection is exact for vertical rays.
  const Eigen::AlignedBox3d box = terrain.Bounds();
  Require(!box.isEmpty() && std::isfinite(box.max().z()), "TerrainHeight: the scene has no bounded surface");
  const double z0 = box.max().z() + 1.0;
  const double t = terrain.Intersect(Eigen::Vector3d(x, y, z0), -Eigen::Vector3d::UnitZ(), z0 - box.min().z() + 1.0);
  Require(t > 0.0, "TerrainHeight: (x, y) lies outside the terrain");
  return z0 - t;
}

}  // namespace voxfuse::sim
