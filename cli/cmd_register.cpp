// voxfuse register: align a source cloud to a target cloud (point/plane ICP) or to a TSDF (point-to-SDF).
#include "args.hpp"
#include "command.hpp"
#include "json.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/fusion/integrate_scan.hpp>
#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>
#include <voxfuse/io/vdb_io.hpp>
#include <voxfuse/recognition/global_registration.hpp>
#include <voxfuse/registration/cloud_prep.hpp>
#include <voxfuse/registration/icp.hpp>
#include <voxfuse/registration/register_to_sdf.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>

namespace voxfuse::cli {
namespace {

/// Reads a cloud to register; one with fewer than 3 finite points cannot constrain a pose.
PointCloud ReadRegistrationCloud(const std::filesystem::path& file, const char* role) {
  PointCloud cloud = io::ReadPointCloud(file);
  size_t finite = 0;
  for (const auto& p : cloud.points) finite += p.allFinite();
  if (finite < 3)
    throw Error(file.string() + ": " + role + " cloud has " + std::to_string(finite) + " finite point(s) of " +
                std::to_string(cloud.size()) + "; registration needs at least 3");
  return cloud;
}

/// Point-to-SDF needs a volume: a .vdb map as is, or a cloud (already read) fused as one scan from its viewpoint.
Volume TargetVolume(const std::filesystem::path& file, const PointCloud& target, double voxel, double trunc,
                    int threads) {
  if (target.empty()) throw Error(file.string() + ": target cloud has no points");
  const Pose T_world_sensor = target.T_cloud_sensor.value_or(Pose::Identity());
  const PointCloud points_sensor = Transformed(target, T_world_sensor.inverse());
  VolumeConfig vc;
  vc.voxel_size_m = voxel;
  vc.truncation_m = trunc;
  Volume volume(vc);
  ScanIntegrationConfig sc;
  sc.min_range_m = 0.0;
  sc.max_range_m = 1e6;
  sc.num_threads = threads;
  IntegrateScan(volume, points_sensor, T_world_sensor, sc);
  return volume;
}

int Run(const std::vector<std::string>& raw) {
  Args args(
      "voxfuse register --source A --target B [--init T.txt] [--method point|plane|sdf|global] [--max-dist M]\n"
      "                 [--resolution M] [--seed S] [--final-dist M] [--normal-radius M] [--source-voxel M] "
      "[--target-voxel M] [--min-range M]\n"
      "                 [--lidar] [--translation-eps M] [--rotation-eps RAD] [--voxel M --trunc M] [--threads N] "
      "[--json]",
      {{"source", "source cloud (.pcd, .ply, .bin)", true, false, ""},
       {"target", "target cloud (.pcd, .ply, .bin), or a .vdb map for --method sdf", true, false, ""},
       {"init", "initial T_target_source as a 4x4 row-major text matrix (default identity)", true, false, ""},
       {"method",
        "point (point-to-point ICP), plane (point-to-plane ICP), sdf (point-to-SDF) or global "
        "(keypoints + SHOT + RANSAC, then ICP: needs no initial pose)",
        true, false, "plane"},
       {"resolution", "global: working resolution [m]; radii scale with it (bunny 0.002, rooms 0.025)", true, false,
        "0.01"},
       {"seed", "global: RANSAC seed", true, false, "0"},
       {"max-dist", "ICP: first correspondence distance [m] (0 = derive: min(extent / 10, 20 x sampling radius))", true,
        false, "0"},
       {"final-dist",
        "ICP: halve the distance after each convergence down to this [m] (0 = derive: the sampling "
        "radius)",
        true, false, "0"},
       {"normal-radius", "plane: PCA neighbours within this [m] (0 = 4 x the first correspondence distance)", true,
        false, "0"},
       {"source-voxel", "ICP: voxel-downsample the source first [m] (0 = off)", true, false, "0"},
       {"target-voxel",
        "ICP: voxel-downsample the target first [m], its planes then from the downsampled cloud (0 = off; "
        "default: the --source-voxel)",
        true, false, ""},
       {"min-range", "ICP: ignore points closer than this to each cloud's sensor [m] (lidar ego returns; 0 = off)",
        true, false, "0"},
       {"iterations", "Gauss-Newton steps per stage / level", true, false, "50"},
       {"translation-eps", "ICP: a stage converges once a step moves less than this x (stage / final distance) [m]",
        true, false, "1e-5"},
       {"rotation-eps", "ICP: ... and rotates less than this x (stage / final distance) [rad]", true, false, "1e-5"},
       {"lidar",
        "ICP defaults for vehicle lidar scans (each overridden by its own flag): --source-voxel 0.1 (both clouds), "
        "--min-range 1.5, --max-dist 1, --final-dist 0.1, --translation-eps 1e-3, --rotation-eps 1e-3",
        false, false, ""},
       {"voxel", "sdf with a cloud target: voxel size of the volume fused from it [m]", true, false, "0.02"},
       {"trunc", "sdf with a cloud target: truncation distance [m]", true, false, "0.08"},
       {"threads", "threads (0 = all cores)", true, false, "0"},
       {"json", "print one JSON object", false, false, ""}},
      raw);
  if (args.help()) {
    std::cout << "Estimates T_target_source, the pose mapping source points into the target frame.\n"
                 "  plane: point-to-plane ICP (target normals from the file, else PCA over 16 neighbours)\n"
                 "  point: point-to-point ICP\n"
                 "  sdf:   point-to-SDF against a TSDF: a .vdb target is used as is; a cloud target is first fused\n"
                 "         as one lidar-style scan from its viewpoint (PCD VIEWPOINT, else the origin) into a\n"
                 "         volume of --voxel / --trunc.\n"
                 "ICP distances left at 0 are derived from the clouds (sampling radius = median distance to the 8th\n"
                 "nearest neighbour on a sample, extent = bounding-box diagonal) and printed (--json: \"derived\"). "
                 "For vehicle\n"
                 "lidar scans --min-range 1.5 drops the vehicle's own returns; --lidar sets the lidar values of every\n"
                 "ICP flag not given (both clouds at 0.1 m, 1 m -> 0.1 m, 1 mm / 1e-3 rad steps).\n"
                 "--json: seconds = everything after reading the two files; seconds_by_stage = its parts.\n\n"
              << args.HelpText();
    return 0;
  }
  const std::string method = args.Get("method");
  if (method != "point" && method != "plane" && method != "sdf" && method != "global")
    throw UsageError("--method must be point, plane, sdf or global");
  const long threads = args.GetInt("threads"), iterations = args.GetInt("iterations");
  if (iterations < 1) throw UsageError("--iterations must be >= 1");
  const Pose T_init = args.Has("init") ? io::ReadPoseMatrix(args.Get("init")) : Pose::Identity();
  const PointCloud source = ReadRegistrationCloud(args.Get("source"), "source");
  // A .vdb target (sdf) is read here too; a cloud target of sdf is fused inside the timed region.
  const std::filesystem::path target_file = args.Get("target");
  const bool vdb_target = method == "sdf" && target_file.extension() == ".vdb";
  const std::unique_ptr<Volume> target_map =
      vdb_target ? std::make_unique<Volume>(io::LoadVolume(target_file)) : nullptr;
  const PointCloud target = vdb_target ? PointCloud{} : ReadRegistrationCloud(target_file, "target");

  // `seconds`: everything after reading the two files; `seconds_by_stage`: its parts (ICP).
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::pair<std::string, double>> stages;
  RegistrationResult result;
  JsonObject derived;  // ICP: the scale measures and the settings derived from them
  bool has_derived = false;
  if (method == "global") {
    recognition::GlobalRegistrationConfig c =
        recognition::GlobalRegistrationConfigForResolution(args.GetPositive("resolution"));
    const long seed = args.GetInt("seed");
    if (seed < 0) throw UsageError("--seed must be >= 0");
    c.ransac.seed = static_cast<std::uint64_t>(seed);
    c.num_threads = static_cast<int>(threads);
    result = recognition::GlobalRegistration(Transformed(source, T_init), target, c);
    result.T_target_source = result.T_target_source * T_init;
  } else if (method == "sdf") {
    const double voxel = args.GetPositive("voxel"), trunc = args.GetPositive("trunc");
    const Volume fused = vdb_target ? Volume(VolumeConfig{})
                                    : TargetVolume(target_file, target, voxel, trunc, static_cast<int>(threads));
    const Volume& volume = vdb_target ? *target_map : fused;
    SdfRegistrationConfig c;
    c.max_iterations = static_cast<int>(iterations);
    c.num_threads = static_cast<int>(threads);
    c.kernel.scale_m = 0.5 * volume.voxel_size_m();
    result = RegisterToSdf(volume, source.points, T_init, c);
  } else {
    // --lidar: the lidar values of the flags not given (registration/README.md, bench/registration/RESULTS.md).
    const bool lidar = args.Has("lidar");
    const auto Preset = [&](const char* name, double lidar_value) {
      return lidar && !args.Has(name) ? lidar_value : args.GetDouble(name);
    };
    IcpPointToPlaneConfig c;
    c.max_correspondence_distance_m = Preset("max-dist", 1.0);
    if (!(c.max_correspondence_distance_m >= 0) || !std::isfinite(c.max_correspondence_distance_m))
      throw UsageError("--max-dist must be >= 0");
    c.final_correspondence_distance_m = Preset("final-dist", 0.1);
    if (!(c.final_correspondence_distance_m >= 0) || !std::isfinite(c.final_correspondence_distance_m) ||
        (c.max_correspondence_distance_m > 0 && c.final_correspondence_distance_m > c.max_correspondence_distance_m))
      throw UsageError("--final-dist must be in [0, --max-dist]");
    c.normal_radius_m = args.GetDouble("normal-radius");
    if (!(c.normal_radius_m >= 0) || !std::isfinite(c.normal_radius_m))
      throw UsageError("--normal-radius must be >= 0");
    c.source_voxel_m = Preset("source-voxel", 0.1);
    if (!(c.source_voxel_m >= 0) || !std::isfinite(c.source_voxel_m)) throw UsageError("--source-voxel must be >= 0");
    c.target_voxel_m = args.Has("target-voxel") ? args.GetDouble("target-voxel") : c.source_voxel_m;
    if (!(c.target_voxel_m >= 0) || !std::isfinite(c.target_voxel_m)) throw UsageError("--target-voxel must be >= 0");
    c.min_range_m = Preset("min-range", 1.5);
    if (!(c.min_range_m >= 0) || !std::isfinite(c.min_range_m)) throw UsageError("--min-range must be >= 0");
    c.max_iterations = static_cast<int>(iterations);
    c.num_threads = static_cast<int>(threads);
    c.translation_eps_m = Preset("translation-eps", 1e-3);
    c.rotation_eps_rad = Preset("rotation-eps", 1e-3);
    if (!(c.translation_eps_m > 0) || !(c.rotation_eps_rad > 0) || !std::isfinite(c.translation_eps_m) ||
        !std::isfinite(c.rotation_eps_rad))
      throw UsageError("--translation-eps and --rotation-eps must be positive");
    if (c.max_correspondence_distance_m > 0 && c.final_correspondence_distance_m > 0) {
      // Nothing to derive: ICP crops (together with its downsampling) and times every part itself.
      result = method == "plane"
                   ? IcpPointToPlane(source, target, T_init, c)
                   : IcpPointToPoint(source, target, T_init, static_cast<const IcpPointToPointConfig&>(c));
      stages = result.seconds_by_stage;
    } else {
      // Derive here (on the clouds ICP will see) so that the values used can be printed; ICP keeps set fields.
      const PointCloud src = c.min_range_m > 0 ? CropNearSensor(source, c.min_range_m) : source;
      const PointCloud tgt = c.min_range_m > 0 ? CropNearSensor(target, c.min_range_m) : target;
      const auto cropped = std::chrono::steady_clock::now();
      if (c.min_range_m > 0) stages.emplace_back("crop", std::chrono::duration<double>(cropped - start).count());
      const IcpDerivedDefaults d = method == "plane"
                                       ? DeriveIcpDefaults(src, tgt, c)
                                       : DeriveIcpDefaults(src, tgt, static_cast<IcpPointToPointConfig&>(c));
      if (!d.filled.empty()) {  // the clouds were measured: print the measures and what was derived from them
        derived.Add("sampling_radius_m", d.sampling_radius_m).Add("extent_m", d.extent_m);
        for (const auto& [name, value] : d.filled) derived.Add(name, value);
        has_derived = true;
      }
      stages.emplace_back("derive", std::chrono::duration<double>(std::chrono::steady_clock::now() - cropped).count());
      c.min_range_m = 0.0;  // already applied
      result = method == "plane" ? IcpPointToPlane(src, tgt, T_init, c)
                                 : IcpPointToPoint(src, tgt, T_init, static_cast<const IcpPointToPointConfig&>(c));
      stages.insert(stages.end(), result.seconds_by_stage.begin(), result.seconds_by_stage.end());
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  if (args.Has("json")) {
    JsonObject json;
    json.Add("method", method)
        .Add("T_target_source", result.T_target_source)
        .Add("iterations", result.iterations)
        .Add("converged", result.converged)
        .Add("points_used", result.points_used)
        .Add("score", result.score)
        .Add("rmse", result.rmse)
        .Add("source_points", source.size())
        .Add("seconds", seconds);
    if (!stages.empty()) {
      JsonObject by_stage;
      for (const auto& [name, s] : stages) by_stage.Add(name, s);
      json.Add("seconds_by_stage", by_stage);
    }
    if (has_derived) json.Add("derived", derived);
    std::cout << json.str() << "\n";
  } else {
    std::cout << std::setprecision(9) << "T_target_source:\n"
              << result.T_target_source.matrix() << "\n"
              << std::setprecision(6) << "method " << method << ", " << result.iterations << " iterations, "
              << (result.converged ? "converged" : "NOT converged") << ", " << result.points_used
              << " points used, score " << result.score << " m, rmse " << result.rmse << " m, " << seconds << " s\n";
    if (has_derived) std::cout << "derived: " << derived.str() << "\n";
  }
  return 0;
}

const bool kRegistered = RegisterCommand({"register", "align a cloud to a cloud (ICP) or to a TSDF map", Run});

}  // namespace
}  // namespace voxfuse::cli
