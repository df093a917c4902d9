// voxfuse track: frame-to-model tracking of a depth log or lidar log from (at most) the first ground-truth pose.
#include "args.hpp"
#include "command.hpp"
#include "json.hpp"
#include "progress.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/mesh.hpp>
#include <voxfuse/core/raycast.hpp>
#include <voxfuse/fusion/bounded_map.hpp>
#include <voxfuse/io/depth_log.hpp>
#include <voxfuse/io/image_io.hpp>
#include <voxfuse/io/kitti.hpp>
#include <voxfuse/io/mesh_io.hpp>
#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>
#include <voxfuse/io/vdb_io.hpp>
#include <voxfuse/registration/tracking.hpp>
#include <voxfuse/registration/trajectory_eval.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>

namespace voxfuse::cli {
namespace {

/// Where the preview is rendered from: the middle tracked pose (the last one for a bounded map, which holds only
/// the surroundings of the last pose), backed off 0.5 m along its view (depth logs), or above it looking down
/// (lidar).
Pose PreviewPose(const std::vector<Pose>& poses, bool lidar, bool bounded) {
  const Pose mid = bounded ? poses.back() : poses[poses.size() / 2];
  if (!lidar) {
    Pose T = mid;
    T.translation() -= 0.5 * mid.linear().col(2);
    return T;
  }
  const Eigen::Vector3d c = mid.translation();
  return LookAt(c + Eigen::Vector3d(-15.0, 0.0, 25.0), c, Eigen::Vector3d::UnitX());
}

int Run(const std::vector<std::string>& raw) {
  Args args(
      "voxfuse track (--depth-log DIR | --tum DIR | --kitti DIR) --voxel M --trunc M --out DIR [--frames N]\n"
      "              [--stride N] [--max-depth M] [--keep-radius M] [--threads N] [--json]",
      {{"depth-log", "7-Scenes-layout depth log folder (frames/frame-NNNNNN.depth.png + pose.txt)", true, false, ""},
       {"tum", "TUM RGB-D folder (depth.txt, groundtruth.txt)", true, false, ""},
       {"kitti", "KITTI-layout lidar log (velodyne/*.bin, optional poses.txt)", true, false, ""},
       {"voxel", "voxel size [m]", true, false, "0.01"},
       {"trunc", "truncation distance [m]", true, false, "0.04"},
       {"out", "output folder for trajectory.txt, map.vdb, mesh.ply, preview.png", true, false, ""},
       {"frames", "track at most this many frames (0 = all)", true, false, "0"},
       {"stride", "depth logs: use every n-th pixel in u and v for registration", true, false, "4"},
       {"max-depth", "depth logs: ignore depth beyond this [m]", true, false, "5"},
       {"scan-voxel", "lidar: voxel-downsample scans for registration [m]", true, false, "0.2"},
       {"keep-radius", "bounded map: after each fused frame, forget the map beyond this distance of the sensor [m] "
                       "(0 = keep all)", true, false, "0"},
       {"threads", "threads (0 = all cores)", true, false, "0"},
       {"json", "print the summary as one JSON object", false, false, ""}},
      raw);
  if (args.help()) {
    std::cout << "Tracks the sensor frame to model: each frame is registered to the TSDF built so far (point-to-SDF,\n"
                 "constant-velocity prediction) and fused at the estimate. Only the first ground-truth pose is used\n"
                 "(identity if the log has none). Frames that fail (too few points on the map or mean |sdf| above a\n"
                 "half the truncation) are reported lost and not fused. Writes trajectory.txt (TUM format,\n"
                 "time = the log's timestamp or frame index), map.vdb, mesh.ply, preview.png. With ground truth,\n"
                 "also reports the ATE RMSE (after rigid alignment).\n"
                 "With --keep-radius M the map stays bounded for long runs: after each fused frame, the 8^3-voxel\n"
                 "leaves lying entirely farther than M from the sensor are deleted (EvictBeyondRadius), so map.vdb,\n"
                 "mesh.ply and preview.png show the surroundings of the last pose only.\n\n"
              << args.HelpText();
    return 0;
  }
  const int sources = args.Has("depth-log") + args.Has("tum") + args.Has("kitti");
  if (sources != 1) throw UsageError("give exactly one of --depth-log, --tum, --kitti");
  const double voxel = args.GetPositive("voxel"), trunc = args.GetPositive("trunc");
  if (trunc < voxel) throw UsageError("--trunc must be at least --voxel");
  const long frames_limit = args.GetInt("frames"), stride = args.GetInt("stride"), threads = args.GetInt("threads");
  if (frames_limit < 0 || stride < 1) throw UsageError("--frames >= 0, --stride >= 1");
  const double keep_radius = args.GetDouble("keep-radius");
  if (!std::isfinite(keep_radius) || keep_radius < 0)
    throw UsageError("--keep-radius must be a finite distance >= 0 [m] (0 = keep the whole map)");
  const std::filesystem::path out = args.Get("out");
  PrepareOutputDir(out);

  TrackingConfig tc;
  tc.pixel_stride = static_cast<int>(stride);
  tc.scan_voxel_m = args.GetDouble("scan-voxel");
  if (tc.scan_voxel_m < 0) throw UsageError("--scan-voxel must be >= 0");
  tc.registration.num_threads = static_cast<int>(threads);
  tc.registration.kernel.scale_m = voxel;
  tc.depth_integration.max_depth_m = args.GetPositive("max-depth");
  tc.depth_integration.num_threads = static_cast<int>(threads);
  tc.scan_integration.num_threads = static_cast<int>(threads);

  const bool lidar = args.Has("kitti");
  std::optional<io::DepthLog> depth_log;
  std::optional<io::KittiLog> kitti_log;
  std::vector<std::optional<Pose>> ground_truth;
  std::vector<double> timestamps;
  if (lidar) {
    kitti_log = io::ReadKittiLog(args.Get("kitti"));
    for (size_t i = 0; i < kitti_log->scan_paths.size(); ++i) {
      timestamps.push_back(static_cast<double>(i));
      ground_truth.push_back(kitti_log->T_world_velo.empty() ? std::nullopt
                                                             : std::optional<Pose>(kitti_log->T_world_velo[i]));
    }
  } else {
    depth_log = args.Has("tum") ? io::ReadTumLog(args.Get("tum")) : io::ReadSevenScenesLog(args.Get("depth-log"));
    for (const auto& f : depth_log->frames) {
      timestamps.push_back(f.timestamp);
      ground_truth.push_back(f.T_world_camera);
    }
  }
  size_t count = timestamps.size();
  if (frames_limit > 0) count = std::min(count, static_cast<size_t>(frames_limit));

  VolumeConfig vc;
  vc.voxel_size_m = voxel;
  vc.truncation_m = trunc;
  Volume volume(vc);
  FrameToModelTracker tracker(volume, tc, ground_truth.front().value_or(Pose::Identity()));
  io::Trajectory trajectory;
  std::vector<Pose> est_with_gt, gt;
  size_t tracked = 0, lost = 0, evicted_leaves = 0;
  BoundedMapConfig bounded;
  bounded.radius_m = keep_radius;
  ProgressBar progress("tracking", count);
  const auto start = std::chrono::steady_clock::now();
  for (size_t i = 0; i < count; ++i) {
    const TrackingFrameResult r = lidar ? tracker.AddScan(io::ReadPointCloud(kitti_log->scan_paths[i]))
                                        : tracker.AddDepthFrame(io::LoadDepthFrame(*depth_log, i), depth_log->camera);
    if (keep_radius > 0 && r.integrated)
      evicted_leaves += EvictBeyondRadius(volume, r.T_world_sensor.translation(), bounded).leaves_evicted;
    if (!r.tracked) {
      ++lost;
    } else {
      ++tracked;
      trajectory.timestamps.push_back(timestamps[i]);
      trajectory.poses.push_back(r.T_world_sensor);
      if (ground_truth[i]) {
        est_with_gt.push_back(r.T_world_sensor);
        gt.push_back(*ground_truth[i]);
      }
    }
    progress.Update(i + 1);
  }
  progress.Finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  io::WriteTumTrajectory(out / "trajectory.txt", trajectory);
  io::SaveVolume(volume, out / "map.vdb");
  io::WriteMeshPly(ExtractMesh(volume), out / "mesh.ply");
  if (!trajectory.empty()) {
    const PinholeCamera camera = lidar ? PinholeCamera{} : depth_log->camera;
    RaycastConfig rc;
    rc.max_depth_m = lidar ? 80.0 : 8.0;
    rc.num_threads = static_cast<int>(threads);
    io::WritePng(out / "preview.png", ShadeNormals(Raycast(volume, camera, PreviewPose(trajectory.poses, lidar, keep_radius > 0), rc)));
  }
  std::optional<TrajectoryErrors> errors;
  if (est_with_gt.size() >= 3) errors = EvaluateTrajectory(est_with_gt, gt);

  if (args.Has("json")) {
    JsonObject json;
    json.Add("frames", count)
        .Add("tracked_frames", tracked)
        .Add("lost_frames", lost)
        .Add("frames_per_second", seconds > 0 ? static_cast<double>(count) / seconds : 0.0)
        .Add("seconds", seconds)
        .Add("voxel_size_m", voxel)
        .Add("truncation_m", trunc)
        .Add("active_voxels", volume.ActiveVoxelCount())
        .Add("map_bytes", volume.MemoryBytes())
        .Add("keep_radius_m", keep_radius)
        .Add("evicted_leaves", evicted_leaves);
    if (errors) {
      json.Add("ate_rmse_m", errors->ate_rmse_m)
          .Add("rpe_trans_rmse_m", errors->rpe_trans_rmse_m)
          .Add("rpe_rot_rmse_deg", errors->rpe_rot_rmse_deg);
    }
    json.Add("out", out.string());
    std::cout << json.str() << "\n";
  } else {
    std::cout << "voxfuse track: " << count << " frames, " << tracked << " tracked, " << lost << " lost, "
              << (seconds > 0 ? count / seconds : 0.0) << " frames/s\n";
    if (errors)
      std::cout << "  ATE RMSE vs ground truth: " << errors->ate_rmse_m * 100 << " cm; RPE "
                << errors->rpe_trans_rmse_m * 100 << " cm, " << errors->rpe_rot_rmse_deg << " deg per frame\n";
    if (keep_radius > 0)
      std::cout << "  bounded map: kept within " << keep_radius << " m of the sensor, " << evicted_leaves
                << " leaves evicted, " << volume.MemoryBytes() / 1024 << " KiB left\n";
    std::cout << "  wrote trajectory.txt, map.vdb, mesh.ply, preview.png in " << out.string() << "\n";
  }
  return 0;
}

const bool kRegistered =
    RegisterCommand({"track", "track a depth or lidar log frame-to-model and fuse it (SDF tracker)", Run});

}  // namespace
}  // namespace voxfuse::cli
