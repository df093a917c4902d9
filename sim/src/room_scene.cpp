// Room scene: a closed 4 x 3 x 2.5 m room seen from inside, with furniture, a sphere and a cylinder.
#include <voxfuse/sim/shapes.hpp>

#include <random>

namespace voxfuse::sim {
namespace {

using Eigen::Vector3d;

Pose At(const Vector3d& centre, double yaw_rad = 0.0) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_rad, Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = centre;
  return T;
}

}  // namespace

Scene MakeRoomScene(std::uint32_t seed) {
  // Interior x in [-2, 2], y in [-1.5, 1.5], z in [0, 2.5]. Furniture stands against the walls, outside the
  // RoomViewpoints() loop, and a pedestal with a ball sits inside it; the seed jitters positions and sizes.
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  auto j = [&](double amount) { return amount * jitter(rng); };
  auto s = [&]() { return 1.0 + 0.1 * jitter(rng); };
  Scene scene;
  auto box = [&](const Pose& T, const Vector3d& half) { scene.Add(std::make_shared<Box>(T, half)); };
  scene.Add(std::make_shared<InsideOutBox>(At({0.0, 0.0, 1.25}), Vector3d(2.0, 1.5, 1.25)));

  // Tall cabinet against +x, shelf against +y, sofa against -y, table in the (-x, -y) corner.
  const double cab_h = 0.6 * s();
  box(At({1.75, 0.75 + j(0.1), cab_h}), {0.25, 0.4 * s(), cab_h});
  const double shelf_h = 0.9 * s();
  box(At({-0.6 + j(0.15), 1.35, shelf_h}), {0.5 * s(), 0.15, shelf_h});
  const Vector3d sofa(0.6 + j(0.15), -1.25, 0.0);
  box(At(sofa + Vector3d(0, 0, 0.22)), {0.6, 0.25, 0.22});
  box(At(sofa + Vector3d(0, -0.17, 0.5)), {0.6, 0.08, 0.3});
  const Vector3d table(-1.45 + j(0.08), -0.95 + j(0.05), 0.74 * s());
  box(At(table), {0.4, 0.3, 0.02});
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      const double leg_half = 0.5 * (table.z() - 0.02);
      box(At({table.x() + sx * 0.36, table.y() + sy * 0.26, leg_half}), {0.02, 0.02, leg_half});
    }
  }
  // A bookcase beside the sofa and a floor lamp in the (+x, -y) corner: edges facing along x.
  const double book_h = 0.8 * s();
  box(At({-0.55 + j(0.08), -1.35, book_h}), {0.25, 0.15, book_h});
  const Vector3d lamp(1.55 + j(0.1), -1.15 + j(0.1), 0.0);
  scene.Add(std::make_shared<Cylinder>(lamp, lamp + Vector3d(0, 0, 1.5), 0.04));
  scene.Add(std::make_shared<Cylinder>(lamp + Vector3d(0, 0, 1.4), lamp + Vector3d(0, 0, 1.7), 0.18));
  // A floor-to-ceiling pillar in the +y wall and a turned armchair-sized block beside it: x-facing and
  // oblique faces where the +y wall would otherwise dominate the view.
  box(At({0.2 + j(0.05), 1.38, 1.25}), {0.12, 0.12, 1.25});
  box(At({0.75 + j(0.08), 1.15, 0.4}, 0.5 + j(0.15)), {0.3, 0.28, 0.4});
  // Centre: a cylindrical pedestal carrying a ball, and a turned crate on the floor.
  const Vector3d ped(0.1 + j(0.05), 0.05 + j(0.05), 0.0);
  const double ped_h = 0.7 * s();
  scene.Add(std::make_shared<Cylinder>(ped, ped + Vector3d(0, 0, ped_h), 0.18));
  const double ball_r = 0.2 * s();
  scene.Add(std::make_shared<Sphere>(ped + Vector3d(0, 0, ped_h + ball_r), ball_r));
  box(At({-0.3 + j(0.05), -0.15 + j(0.05), 0.15}, 0.35 + j(0.3)), {0.15, 0.12, 0.15});
  return scene;
}

}  // namespace voxfuse::sim
