// voxfuse demo: the whole job on the built-in engine scene, checked against its exact geometry.
#include "args.hpp"
#include "command.hpp"
#include "json.hpp"
#include "progress.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/mesh.hpp>
#include <voxfuse/core/raycast.hpp>
#include <voxfuse/fusion/integrate_depth.hpp>
#include <voxfuse/io/image_io.hpp>
#include <voxfuse/io/mesh_io.hpp>
#include <voxfuse/io/vdb_io.hpp>
#include <voxfuse/recognition/detect.hpp>
#include <voxfuse/recognition/part_model.hpp>
#include <voxfuse/sim/part_scan.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>

namespace voxfuse::cli {
namespace {

struct SurfaceError {
  double mean_m = 0.0;
  double p95_m = 0.0;
};

/// Distance of every mesh vertex to the true surface (the scene's exact signed distance).
SurfaceError MeasureSurfaceError(const TriangleMesh& mesh, const sim::Scene& scene) {
  std::vector<double> errors(mesh.vertices.size());
#pragma omp parallel for schedule(static)
  for (int i = 0; i < static_cast<int>(errors.size()); ++i)
    errors[i] = std::abs(scene.SignedDistance(mesh.vertices[i]));
  SurfaceError result;
  if (errors.empty()) return result;
  for (double e : errors) result.mean_m += e;
  result.mean_m /= errors.size();
  const size_t k = std::min(errors.size() - 1, static_cast<size_t>(0.95 * errors.size()));
  std::nth_element(errors.begin(), errors.begin() + k, errors.end());
  result.p95_m = errors[k];
  return result;
}

struct DetectionOutcome {
  bool found = false;  ///< a verified instance exists
  recognition::Instance best;
  double translation_error_m = 0.0, rotation_error_deg = 0.0;
  size_t instances = 0;
  double seconds = 0.0;
};

/// Finds the oil-filter triplet in the fused map (model: a virtual scan of the part from below) and measures the
/// best instance against the scene's ground truth.
DetectionOutcome DetectFilters(const Volume& volume, const sim::Scene& scene, recognition::KeypointMethod method,
                               int threads) {
  const auto start = std::chrono::steady_clock::now();
  const double voxel = volume.voxel_size_m();
  sim::VirtualScanConfig scan;
  scan.camera.noise_sigma_at_1m_m = 0.0;
  scan.camera.num_threads = threads;
  scan.view_directions = sim::ViewDirectionsFromBelow();  // the demo's cameras are below
  const PointCloud model = recognition::UniformSubsample(sim::VirtualScan(sim::MakeOilFilterTriplet(), scan), voxel);
  recognition::DetectConfig config = recognition::DetectConfigForResolution(voxel, method);
  config.num_threads = threads;
  // A fused TSDF surface against an exact scan: PCL's 0.25 keeps too few true matches for a consistency group
  // (test/recognition/engine_fixture.hpp measures it); 0.6 finds the triplet.
  config.match.max_squared_distance = 0.6f;
  const std::vector<recognition::Instance> instances =
      recognition::DetectPart(recognition::DetectionScene::FromVolume(volume), model, config).instances;
  DetectionOutcome out;
  out.instances = instances.size();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (instances.empty() || scene.parts.empty()) return out;
  out.best = instances.front();  // verified first, best score first
  out.found = out.best.verified;
  const Pose& truth = scene.parts[0].T_world_part;
  out.translation_error_m = (out.best.T_scene_model.translation() - truth.translation()).norm();
  out.rotation_error_deg = recognition::RotationDistanceDeg(out.best.T_scene_model, truth);
  return out;
}

/// An oblique view from below of the filters' side of the engine, for a person to look at.
Pose PreviewPose(const sim::Scene& scene) {
  const Eigen::Vector3d target = scene.parts.empty() ? Eigen::Vector3d(scene.Bounds().center())
                                                     : Eigen::Vector3d(scene.parts[0].T_world_part.translation());
  const Eigen::Vector3d eye = target + Eigen::Vector3d(0.45, -0.55, -0.75);
  return LookAt(eye, target, Eigen::Vector3d::UnitZ());
}

int Run(const std::vector<std::string>& raw) {
  Args args(
      "voxfuse demo [--out DIR] [--seed S] [--rows R] [--cols C] [--spacing M] [--voxel M] [--trunc M]\n               "
      "      [--keypoints uniform|iss|harris|sift] [--no-detect] [--json]",
      {{"out", "output folder for map.vdb, mesh.ply, preview.png", true, false, "demo_out"},
       {"seed", "engine scene seed (places the oil filters)", true, false, "1"},
       {"rows", "viewpoint grid rows (>= 3)", true, false, "3"},
       {"cols", "viewpoint grid columns (>= 3)", true, false, "3"},
       {"spacing", "viewpoint grid spacing [m]", true, false, "0.25"},
       {"voxel", "voxel size [m]", true, false, "0.005"},
       {"trunc", "truncation distance [m]", true, false, "0.02"},
       {"noise", "depth noise sigma at 1 m [m] (grows with depth squared)", true, false, "0.0015"},
       {"threads", "threads (0 = all cores)", true, false, "0"},
       {"keypoints", "keypoint detector for finding the filters: uniform | iss | harris | sift", true, false,
        "uniform"},
       {"no-detect", "skip finding the oil filters", false, false, ""},
       {"json", "print the summary as one JSON object", false, false, ""}},
      raw);
  if (args.help()) {
    std::cout
        << "Simulates the engine scene from a viewpoint grid below it, fuses the depth frames into a TSDF,\n"
           "writes map.vdb, mesh.ply and preview.png, measures the mesh against the true surface, then finds the\n"
           "oil-filter triplet in the map and measures its pose against the truth.\n\n"
        << args.HelpText();
    return 0;
  }
  const long rows = args.GetInt("rows"), cols = args.GetInt("cols"), threads = args.GetInt("threads");
  if (rows < 3 || cols < 3 || rows > 20 || cols > 20) throw UsageError("--rows and --cols must be in 3..20");
  const double voxel = args.GetPositive("voxel"), trunc = args.GetPositive("trunc");
  if (voxel < 0.001 || voxel > 0.1) throw UsageError("--voxel must be in [0.001, 0.1] m for this scene");
  const double noise = args.GetDouble("noise");
  if (noise < 0 || noise > 0.05) throw UsageError("--noise must be in [0, 0.05] m");
  const long seed = args.GetInt("seed");
  if (seed < 0) throw UsageError("--seed must be >= 0");
  recognition::KeypointMethod method;
  try {
    method = recognition::ParseKeypointMethod(args.Get("keypoints"));
  } catch (const Error&) {
    throw UsageError("--keypoints must be uniform, iss, harris or sift");
  }
  const bool detect = !args.Has("no-detect");
  const std::filesystem::path out = args.Get("out");
  std::filesystem::create_directories(out);

  const auto start = std::chrono::steady_clock::now();
  const sim::Scene scene = sim::MakeEngineScene(static_cast<std::uint32_t>(seed));
  const std::vector<Pose> viewpoints =
      sim::EngineViewpoints(static_cast<int>(rows), static_cast<int>(cols), args.GetPositive("spacing"));
  sim::DepthCameraConfig camera_config;
  camera_config.noise_sigma_at_1m_m = noise;
  camera_config.seed = static_cast<std::uint32_t>(seed);
  camera_config.num_threads = static_cast<int>(threads);

  Volume volume(VolumeConfig{voxel, trunc, "m"});
  DepthIntegrationConfig fusion_config;
  fusion_config.min_depth_m = camera_config.min_range_m;
  fusion_config.max_depth_m = camera_config.max_range_m;
  fusion_config.num_threads = static_cast<int>(threads);
  ProgressBar progress("fusing", viewpoints.size());
  size_t points = 0;
  for (size_t i = 0; i < viewpoints.size(); ++i) {
    const DepthImage depth = sim::RenderDepth(scene, camera_config, viewpoints[i], static_cast<std::uint32_t>(i));
    points += IntegrateDepth(volume, depth, camera_config.camera, viewpoints[i], fusion_config).points;
    progress.Update(i + 1);
  }
  progress.Finish();

  const TriangleMesh mesh = ExtractMesh(volume);
  const SurfaceError error = MeasureSurfaceError(mesh, scene);
  io::SaveVolume(volume, out / "map.vdb");
  io::WriteMeshPly(mesh, out / "mesh.ply");
  RaycastConfig raycast_config;
  raycast_config.max_depth_m = 4.0;
  io::WritePng(out / "preview.png",
               ShadeNormals(Raycast(volume, camera_config.camera, PreviewPose(scene), raycast_config)));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const DetectionOutcome found =
      detect ? DetectFilters(volume, scene, method, static_cast<int>(threads)) : DetectionOutcome{};

  if (args.Has("json")) {
    JsonObject json;
    json.Add("scene", "engine")
        .Add("seed", static_cast<long long>(seed))
        .Add("frames", viewpoints.size())
        .Add("points", points)
        .Add("voxel_size_m", voxel)
        .Add("truncation_m", trunc)
        .Add("active_voxels", volume.ActiveVoxelCount())
        .Add("memory_bytes", volume.MemoryBytes())
        .Add("mesh_vertices", mesh.vertices.size())
        .Add("mesh_triangles", mesh.triangles.size())
        .Add("mean_surface_error_m", error.mean_m)
        .Add("p95_surface_error_m", error.p95_m)
        .Add("mean_surface_error_voxels", error.mean_m / voxel)
        .Add("seconds", seconds)
        .Add("out", out.string());
    if (detect) {
      json.Add("keypoints", recognition::ToString(method))
          .Add("filters_found", found.found)
          .Add("instances", found.instances)
          .Add("detect_seconds", found.seconds);
      if (found.instances > 0)
        json.Add("filters_translation_error_m", found.translation_error_m)
            .Add("filters_rotation_error_deg", found.rotation_error_deg)
            .Add("filters_score_m", found.best.score)
            .Add("filters_surface_fraction", found.best.surface_fraction);
    }
    std::cout << json.str() << "\n";
  } else {
    std::cout << "voxfuse demo: engine scene (seed " << seed << "), " << viewpoints.size() << " depth frames from a "
              << rows << "x" << cols << " grid below the engine\n"
              << "  fused " << points << " depth pixels into " << volume.ActiveVoxelCount() << " voxels of "
              << voxel * 100 << " cm (" << volume.MemoryBytes() / (1024.0 * 1024.0) << " MiB)\n"
              << "  mesh: " << mesh.vertices.size() << " vertices, " << mesh.triangles.size() << " triangles\n"
              << "  surface error vs ground truth: mean " << error.mean_m * 1000 << " mm (" << error.mean_m / voxel
              << " voxel), p95 " << error.p95_m * 1000 << " mm\n"
              << "  wrote " << (out / "map.vdb").string() << ", " << (out / "mesh.ply").string() << ", "
              << (out / "preview.png").string() << " in " << seconds << " s\n";
    if (detect && found.instances == 0) {
      std::cout << "  oil filters (" << recognition::ToString(method) << " keypoints): no instance found in "
                << found.seconds << " s\n";
    } else if (detect) {
      std::cout << "  oil filters (" << recognition::ToString(method)
                << " keypoints): " << (found.found ? "found" : "best instance NOT verified") << ", pose error "
                << found.translation_error_m * 1000 << " mm, " << found.rotation_error_deg << " deg (score "
                << found.best.score * 1000 << " mm, " << found.best.surface_fraction * 100 << " % on the surface) in "
                << found.seconds << " s\n";
    }
  }
  return 0;
}

const bool kRegistered = RegisterCommand({"demo", "simulate the engine scene, fuse it, mesh it and check it", Run});

}  // namespace
}  // namespace voxfuse::cli
