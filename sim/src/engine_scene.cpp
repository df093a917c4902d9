// Engine scene: block with ribs, pipes and brackets on a support frame; an oil-filter triplet hangs below it.
#include <voxfuse/core/error.hpp>
#include <voxfuse/sim/sensors.hpp>
#include <voxfuse/sim/shapes.hpp>

#include <algorithm>
#include <cmath>
#include <random>

namespace voxfuse::sim {
namespace {

using Eigen::Vector3d;

constexpr double kBlockBottomZ = 0.60;      // underside of the engine block [m]
constexpr double kNominalClearance = 0.04;  // nominal gap between the part's plate and the block [m]
constexpr double kCameraZ = -0.35;          // height of the EngineViewpoints grid [m]

void AddBox(Scene* scene, const Vector3d& centre, const Vector3d& half) {
  scene->Add(std::make_shared<Box>(Pose(Eigen::Translation3d(centre)), half));
}

// The part in its frame: origin at the centre of the plate's top face, z up, filters hanging along -z.
// Filter centres form a scalene triangle and the plate carries a tab with a bolt on one end only, so no
// rotation maps the part onto itself.
void AddTriplet(Scene* scene, const Pose& T_world_part, const EngineSceneConfig& config) {
  const double r = config.filter_radius_m, len = config.filter_length_m;
  constexpr double kPlate = 0.012;  // plate thickness [m]
  auto box = [&](const Vector3d& c, const Vector3d& half) {
    scene->Add(std::make_shared<Box>(T_world_part * Eigen::Translation3d(c), half));
  };
  box({0.01, 0.0, -0.5 * kPlate}, {0.20, 0.095, 0.5 * kPlate});   // mounting plate
  box({0.24, 0.03, -0.5 * kPlate}, {0.03, 0.035, 0.5 * kPlate});  // tab on the +x end
  scene->Add(std::make_shared<Cylinder>(T_world_part * Vector3d(0.245, 0.04, -kPlate),
                                        T_world_part * Vector3d(0.245, 0.04, -kPlate - 0.02), 0.012));  // bolt
  const Eigen::Vector2d centres[3] = {{-0.12, -0.03}, {0.0, 0.04}, {0.14, -0.02}};
  for (const auto& c : centres) {
    scene->Add(std::make_shared<Cylinder>(T_world_part * Vector3d(c.x(), c.y(), -kPlate),
                                          T_world_part * Vector3d(c.x(), c.y(), -kPlate - len), r));
  }
}

void ValidateConfig(const EngineSceneConfig& config) {
  Require(config.filter_radius_m > 0.0 && config.filter_radius_m <= 0.065,
          "EngineSceneConfig.filter_radius_m must be in (0, 0.065] (the filters must not overlap)");
  Require(config.filter_length_m > 0.0 && config.filter_length_m <= 0.4,
          "EngineSceneConfig.filter_length_m must be in (0, 0.4]");
  Require(config.max_part_offset_m >= 0.0 && config.max_part_offset_m <= 0.25,
          "EngineSceneConfig.max_part_offset_m must be in [0, 0.25]");
  Require(config.max_part_rotation_deg >= 0.0 && config.max_part_rotation_deg <= 30.0,
          "EngineSceneConfig.max_part_rotation_deg must be in [0, 30]");
}

void AddEngine(Scene* scene) {
  AddBox(scene, {0.0, 0.0, 0.80}, {0.40, 0.25, 0.20});  // block, z 0.60 .. 1.00
  AddBox(scene, {0.0, 0.0, 1.07}, {0.36, 0.20, 0.07});  // cylinder head
  scene->Add(std::make_shared<Capsule>(Vector3d(-0.28, 0.0, 1.17), Vector3d(0.28, 0.0, 1.17), 0.05));  // cover
  for (double x : {-0.33, -0.11, 0.05, 0.33}) {  // cooling ribs on both sides
    for (double side : {-1.0, 1.0}) AddBox(scene, {x, side * 0.265, 0.80}, {0.01, 0.015, 0.17});
  }
  // Pulleys on the front (+x), flywheel housing at the back (-x).
  scene->Add(std::make_shared<Cylinder>(Vector3d(0.40, 0.05, 0.76), Vector3d(0.45, 0.05, 0.76), 0.10));
  scene->Add(std::make_shared<Cylinder>(Vector3d(0.40, -0.15, 0.92), Vector3d(0.44, -0.15, 0.92), 0.05));
  scene->Add(std::make_shared<Cylinder>(Vector3d(-0.46, 0.0, 0.79), Vector3d(-0.40, 0.0, 0.79), 0.18));
  // Intake runners and plenum (+y), exhaust runners and collector (-y), a coolant hose.
  for (double x : {-0.24, -0.08, 0.08, 0.24}) {
    scene->Add(std::make_shared<Capsule>(Vector3d(x, 0.18, 1.10), Vector3d(x, 0.34, 1.00), 0.025));
    scene->Add(std::make_shared<Capsule>(Vector3d(x, -0.18, 1.06), Vector3d(x, -0.32, 0.94), 0.022));
  }
  scene->Add(std::make_shared<Capsule>(Vector3d(-0.30, 0.35, 1.00), Vector3d(0.30, 0.35, 1.00), 0.045));
  scene->Add(std::make_shared<Capsule>(Vector3d(-0.26, -0.33, 0.93), Vector3d(0.36, -0.33, 0.90), 0.035));
  scene->Add(std::make_shared<Capsule>(Vector3d(0.36, -0.33, 0.90), Vector3d(0.62, -0.30, 0.96), 0.035));
  scene->Add(std::make_shared<Capsule>(Vector3d(0.42, 0.16, 0.96), Vector3d(0.42, 0.16, 1.18), 0.02));
}

void AddSupportFrame(Scene* scene) {
  for (double side : {-1.0, 1.0}) {
    AddBox(scene, {0.0, side * 0.42, 0.72}, {0.60, 0.025, 0.03});                                // rail, z 0.69 .. 0.75
    for (double x : {-0.55, 0.55}) AddBox(scene, {x, side * 0.42, 0.05}, {0.025, 0.025, 0.64});  // leg
    for (double x : {-0.22, 0.22}) {  // engine mount: plate on the rail, gusset on the block side
      AddBox(scene, {x, side * 0.335, 0.758}, {0.04, 0.085, 0.008});
      AddBox(scene, {x, side * 0.26, 0.70}, {0.04, 0.01, 0.05});
    }
  }
  for (double x : {-0.55, 0.55}) AddBox(scene, {x, 0.0, -0.50}, {0.02, 0.42, 0.02});  // cross members
}

}  // namespace

Pose EngineNominalPartPose() {
  Pose T = Pose::Identity();
  T.translation() = Vector3d(-0.02, 0.0, kBlockBottomZ - kNominalClearance);
  return T;
}

Scene MakeOilFilterTriplet(const EngineSceneConfig& config) {
  ValidateConfig(config);
  Scene scene;
  AddTriplet(&scene, Pose::Identity(), config);
  scene.parts.push_back({"oil_filter_triplet", Pose::Identity()});
  return scene;
}

Scene MakeEngineScene(std::uint32_t seed, const EngineSceneConfig& config) {
  ValidateConfig(config);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> offset(-config.max_part_offset_m, config.max_part_offset_m);
  std::uniform_real_distribution<double> angle(0.0, config.max_part_rotation_deg * M_PI / 180.0);
  std::normal_distribution<double> gauss;
  const Vector3d delta(offset(rng), offset(rng), offset(rng));
  Vector3d axis(gauss(rng), gauss(rng), gauss(rng));
  axis = axis.norm() > 1e-9 ? axis.normalized() : Vector3d::UnitZ();
  const Pose nominal = EngineNominalPartPose();
  Pose T_world_part = Pose::Identity();
  T_world_part.linear() = Eigen::AngleAxisd(angle(rng), axis).toRotationMatrix() * nominal.linear();
  T_world_part.translation() = nominal.translation() + delta;
  // Keep the part below the block: lower it until its highest point at most touches the underside.
  Scene probe;
  AddTriplet(&probe, T_world_part, config);
  const double top = probe.Bounds().max().z();  // exact: box and cylinder bounds are tight
  if (top > kBlockBottomZ) T_world_part.translation().z() -= top - kBlockBottomZ;

  Scene scene;
  AddEngine(&scene);
  AddSupportFrame(&scene);
  AddTriplet(&scene, T_world_part, config);
  scene.parts.push_back({"oil_filter_triplet", T_world_part});
  return scene;
}

std::vector<Pose> EngineViewpoints(int rows, int cols, double spacing_m) {
  Pose T_world_plane = Pose::Identity();  // plane z = world z: the cameras look up
  T_world_plane.translation() = EngineNominalPartPose().translation();
  T_world_plane.translation().z() = kCameraZ;
  return ViewpointGrid(T_world_plane, rows, cols, spacing_m);
}

}  // namespace voxfuse::sim
