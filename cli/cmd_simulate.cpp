// voxfuse simulate SCENE: a synthetic log with exact ground truth, in the layouts the readers accept.
#include "args.hpp"
#include "command.hpp"
#include "json.hpp"
#include "progress.hpp"

#include <voxfuse/io/atomic_file.hpp>
#include <voxfuse/io/depth_log.hpp>
#include <voxfuse/io/kitti.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <filesystem>
#include <iostream>

namespace voxfuse::cli {
namespace {

/// Lidar poses 1.8 m above the ground along the x axis, every `step_m`, for the terrain scene.
std::vector<Pose> TerrainPath(const sim::Scene& terrain, int count, double step_m) {
  std::vector<Pose> poses;
  for (int i = 0; i < count; ++i) {
    const double x = -0.5 * step_m * (count - 1) + i * step_m, y = 0.0;
    Pose T_world_sensor = Pose::Identity();
    T_world_sensor.translation() = Eigen::Vector3d(x, y, sim::TerrainHeight(terrain, x, y) + 1.8);
    poses.push_back(T_world_sensor);
  }
  return poses;
}

std::string PartsJson(const sim::Scene& scene, const std::string& name, long seed) {
  std::vector<JsonObject> parts;
  for (const auto& part : scene.parts)
    parts.push_back(JsonObject().Add("name", part.name).Add("T_world_part", part.T_world_part));
  return JsonObject().Add("scene", name).Add("seed", static_cast<long long>(seed)).Add("parts", parts).str() + "\n";
}

int Run(const std::vector<std::string>& raw) {
  Args args("voxfuse simulate (engine|room|terrain) [--seed S] [--frames N] --out DIR [--noise M] [--json]",
            {{"seed", "scene and noise seed", true, false, "1"},
             {"out", "output folder", true, false, ""},
             {"frames", "frames to render (engine: a grid of at least this many; room: a loop; terrain: lidar scans)",
              true, false, "9"},
             {"noise", "depth noise sigma at 1 m, or lidar range noise [m]", true, false, "0.0015"},
             {"json", "print a JSON summary", false, false, ""}},
            raw, 1);
  if (args.help()) {
    std::cout << "Renders a built-in scene with its virtual sensor and writes the log with ground-truth poses:\n"
                 "engine and room as a 7-Scenes depth log (readable by `voxfuse fuse --depth-log`), terrain as a\n"
                 "KITTI lidar log (`--kitti`), plus parts.json with the ground-truth part poses.\n\n"
              << args.HelpText();
    return 0;
  }
  if (args.positionals().size() != 1) throw UsageError("expected a scene name: engine, room or terrain");
  const std::string name = args.positionals()[0];
  const long seed = args.GetInt("seed"), frames = args.GetInt("frames");
  if (seed < 0) throw UsageError("--seed must be >= 0");
  if (frames < 1 || frames > 10000) throw UsageError("--frames must be in 1..10000");
  const double noise = args.GetDouble("noise");
  if (noise < 0 || noise > 0.1) throw UsageError("--noise must be in [0, 0.1] m");
  const std::filesystem::path out = args.Get("out");

  sim::Scene scene;
  if (name == "engine")
    scene = sim::MakeEngineScene(static_cast<std::uint32_t>(seed));
  else if (name == "room")
    scene = sim::MakeRoomScene(static_cast<std::uint32_t>(seed));
  else if (name == "terrain")
    scene = sim::MakeTerrainScene(static_cast<std::uint32_t>(seed));
  else
    throw UsageError("unknown scene '" + name + "' (engine, room or terrain)");

  std::filesystem::create_directories(out);
  size_t written = 0;
  if (name == "terrain") {
    sim::LidarConfig lidar;
    lidar.noise_sigma_m = noise;
    lidar.seed = static_cast<std::uint32_t>(seed);
    const std::vector<Pose> poses = TerrainPath(scene, static_cast<int>(frames), 2.0);
    std::vector<PointCloud> scans;
    ProgressBar progress("scanning", poses.size());
    for (size_t i = 0; i < poses.size(); ++i) {
      scans.push_back(sim::ScanLidar(scene, lidar, poses[i], static_cast<std::uint32_t>(i)));
      progress.Update(i + 1);
    }
    progress.Finish();
    io::WriteKittiLog(out, scans, poses);
    written = scans.size();
  } else {
    std::vector<Pose> poses;
    if (name == "engine") {
      int side = 3;
      while (side * side < frames) ++side;
      poses = sim::EngineViewpoints(side, side, 0.25);
    } else {
      poses = sim::RoomViewpoints(static_cast<int>(frames));
    }
    sim::DepthCameraConfig camera;
    camera.noise_sigma_at_1m_m = noise;
    camera.seed = static_cast<std::uint32_t>(seed);
    std::vector<std::pair<DepthImage, Pose>> log;
    ProgressBar progress("rendering", poses.size());
    for (size_t i = 0; i < poses.size(); ++i) {
      log.emplace_back(sim::RenderDepth(scene, camera, poses[i], static_cast<std::uint32_t>(i)), poses[i]);
      progress.Update(i + 1);
    }
    progress.Finish();
    io::WriteSevenScenesLog(out, camera.camera, 1000.0, log);
    written = log.size();
  }
  io::WriteFileAtomically(out / "parts.json", PartsJson(scene, name, seed));

  if (args.Has("json")) {
    std::cout << JsonObject()
                     .Add("scene", name)
                     .Add("seed", static_cast<long long>(seed))
                     .Add("frames", written)
                     .Add("out", out.string())
                     .str()
              << "\n";
  } else {
    std::cout << "voxfuse simulate: wrote " << written << (name == "terrain" ? " lidar scans" : " depth frames")
              << " of the " << name << " scene (seed " << seed << ") to " << out.string() << "\n";
  }
  return 0;
}

const bool kRegistered = RegisterCommand({"simulate", "render a built-in scene into a log with ground truth", Run});

}  // namespace
}  // namespace voxfuse::cli
