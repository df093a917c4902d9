// voxfuse fuse: a depth log (7-Scenes or TUM) or a KITTI lidar log into map.vdb, mesh.ply and preview.png.
#include "args.hpp"
#include "command.hpp"
#include "json.hpp"
#include "progress.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/mesh.hpp>
#include <voxfuse/core/raycast.hpp>
#include <voxfuse/fusion/integrate.hpp>
#include <voxfuse/io/depth_log.hpp>
#include <voxfuse/io/image_io.hpp>
#include <voxfuse/io/kitti.hpp>
#include <voxfuse/io/mesh_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>
#include <voxfuse/io/vdb_io.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>

namespace voxfuse::cli {
namespace {

namespace fs = std::filesystem;

struct FuseTotals {
  size_t frames = 0, points = 0, voxel_updates = 0;
  size_t frames_without_pose = 0;  ///< depth frames skipped: missing or non-finite pose (7-Scenes: lost tracking)
  double integrate_seconds = 0.0;
  Pose T_world_preview = Pose::Identity();
  double preview_range_m = 10.0;
};

template <typename F>
double Timed(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Frames used: every stride-th, at most max_frames of them.
std::vector<size_t> Selected(size_t count, size_t stride, size_t max_frames) {
  std::vector<size_t> ids;
  for (size_t i = 0; i < count && ids.size() < max_frames; i += stride) ids.push_back(i);
  return ids;
}

// --poses for a depth log: a TUM trajectory, matched to frames by nearest timestamp within 0.02 s.
void OverridePoses(io::DepthLog& log, const fs::path& file) {
  const io::Trajectory traj = io::ReadTumTrajectory(file);
  Require(!traj.empty(), file.string() + ": trajectory holds no poses");
  for (auto& frame : log.frames) {
    size_t best = 0;
    for (size_t i = 1; i < traj.size(); ++i)
      if (std::abs(traj.timestamps[i] - frame.timestamp) < std::abs(traj.timestamps[best] - frame.timestamp)) best = i;
    frame.T_world_camera = std::abs(traj.timestamps[best] - frame.timestamp) <= 0.02
                               ? std::optional<Pose>(traj.poses[best])
                               : std::nullopt;
  }
}

void FuseDepth(const fs::path& log_dir, const io::DepthLog& log, Volume& volume, const DepthIntegrationConfig& config,
               const std::vector<size_t>& ids, FuseTotals& totals) {
  ProgressBar bar("fuse", ids.size());
  std::vector<size_t> used;
  for (size_t n = 0; n < ids.size(); ++n) {
    const io::DepthFrame& frame = log.frames[ids[n]];
    if (frame.T_world_camera) {
      const DepthImage depth = io::LoadDepthFrame(log, ids[n]);
      IntegrationStats stats;
      totals.integrate_seconds +=
          Timed([&] { stats = IntegrateDepth(volume, depth, log.camera, *frame.T_world_camera, config); });
      totals.points += stats.points, totals.voxel_updates += stats.voxel_updates, ++totals.frames;
      used.push_back(ids[n]);
    } else {
      ++totals.frames_without_pose;
    }
    bar.Update(n + 1);
  }
  bar.Finish();
  Require(!used.empty(), log_dir.string() + ": no frame of the log has a finite pose");
  if (totals.frames_without_pose > 0)
    std::cerr << "fuse: skipped " << totals.frames_without_pose
              << " frame(s) without a pose (missing or non-finite pose file)\n";
  // Preview from the middle frame, backed off 0.5 m along its optical axis.
  totals.T_world_preview = *log.frames[used[used.size() / 2]].T_world_camera * Eigen::Translation3d(0, 0, -0.5);
  totals.preview_range_m = config.max_depth_m + 1.0;
}

void FuseKitti(const io::KittiLog& log, Volume& volume, const ScanIntegrationConfig& config,
               const std::vector<size_t>& ids, FuseTotals& totals) {
  Require(log.T_world_velo.size() == log.scan_paths.size(), "fuse: the KITTI log has no poses (give --poses)");
  ProgressBar bar("fuse", ids.size());
  for (size_t n = 0; n < ids.size(); ++n) {
    const PointCloud scan = io::ReadKittiScan(log.scan_paths[ids[n]]);
    IntegrationStats stats;
    totals.integrate_seconds += Timed([&] { stats = IntegrateScan(volume, scan, log.T_world_velo[ids[n]], config); });
    totals.points += stats.points, totals.voxel_updates += stats.voxel_updates, ++totals.frames;
    bar.Update(n + 1);
  }
  bar.Finish();
  // Preview: behind and above the middle scan, looking ahead along the sensor's x axis (z up).
  const Pose& T = log.T_world_velo[ids[ids.size() / 2]];
  const Eigen::Vector3d forward = T.linear().col(0), up = T.linear().col(2), at = T.translation();
  totals.T_world_preview = LookAt(at - 15.0 * forward + 10.0 * up, at + 10.0 * forward, up);
  totals.preview_range_m = 80.0;
}

int Run(const std::vector<std::string>& raw) {
  Args args("voxfuse fuse (--depth-log DIR | --tum DIR | --kitti DIR) [--poses FILE] --voxel M --trunc M --out DIR",
            {{"depth-log", "7-Scenes style depth log folder", true, false, ""},
             {"tum", "TUM RGB-D folder (depth.txt, groundtruth.txt)", true, false, ""},
             {"kitti", "KITTI odometry folder (velodyne/*.bin, poses.txt, calib.txt)", true, false, ""},
             {"poses", "poses to use instead: KITTI poses file, or a TUM trajectory for depth logs", true, false, ""},
             {"voxel", "voxel size [m]", true, false, "0.02"},
             {"trunc", "truncation distance [m]", true, false, "3 voxels"},
             {"out", "output folder (created)", true, false, ""},
             {"threads", "OpenMP threads, 0 = all", true, false, "0"},
             {"max-frames", "fuse at most this many frames", true, false, "all"},
             {"stride", "use every K-th frame", true, false, "1"},
             {"max-depth", "depth camera range [m]", true, false, "5"},
             {"json", "print one JSON object with the statistics", false, false, ""}},
            raw);
  if (args.help()) {
    std::cout << "Fuses a depth or lidar log into a TSDF map; writes map.vdb, mesh.ply and preview.png.\n\n"
              << args.HelpText();
    return 0;
  }
  const int sources = args.Has("depth-log") + args.Has("tum") + args.Has("kitti");
  if (sources != 1) throw UsageError("give exactly one of --depth-log, --tum, --kitti");
  const double voxel = args.GetPositive("voxel");
  const double trunc = args.Has("trunc") ? args.GetPositive("trunc") : 3.0 * voxel;
  if (trunc < voxel) throw UsageError("--trunc must be at least --voxel");
  if (!(voxel > 1e-5 && voxel < 1e3)) throw UsageError("--voxel must be in (1e-5, 1e3) m, got " + args.Get("voxel"));
  const fs::path out = args.Get("out");
  const long threads = args.GetInt("threads");
  const long stride = args.GetInt("stride");
  if (stride < 1) throw UsageError("--stride must be >= 1");
  size_t max_frames = static_cast<size_t>(-1);
  if (args.Has("max-frames")) {
    const long m = args.GetInt("max-frames");
    if (m < 1) throw UsageError("--max-frames must be >= 1");
    max_frames = static_cast<size_t>(m);
  }
  PrepareOutputDir(out);  // before the work: a read-only or file --out fails now, not after the fusion

  Volume volume({voxel, trunc});
  FuseTotals totals;
  if (args.Has("kitti")) {
    const auto poses = args.Optional("poses");
    const io::KittiLog log =
        io::ReadKittiLog(args.Get("kitti"), poses ? std::optional<fs::path>(*poses) : std::nullopt);
    ScanIntegrationConfig config;
    config.num_threads = static_cast<int>(threads);
    FuseKitti(log, volume, config, Selected(log.scan_paths.size(), stride, max_frames), totals);
  } else {
    io::DepthLog log = args.Has("tum") ? io::ReadTumLog(args.Get("tum")) : io::ReadDepthLog(args.Get("depth-log"));
    if (auto poses = args.Optional("poses")) OverridePoses(log, *poses);
    DepthIntegrationConfig config;
    config.num_threads = static_cast<int>(threads);
    config.max_depth_m = args.Has("max-depth") ? args.GetPositive("max-depth") : 5.0;
    FuseDepth(args.Has("tum") ? args.Get("tum") : args.Get("depth-log"), log, volume, config, Selected(log.frames.size(), stride, max_frames), totals);
  }

  if (totals.points == 0)
    throw Error("fuse: no valid measurement in the log (every scan or image is empty or out of range), no map written");
  // The mesh and preview of an earlier run go first, so a run killed while writing never leaves a new map beside
  // an old mesh or preview: the folder holds one run's outputs, or a prefix of them.
  for (const char* stale : {"mesh.ply", "preview.png"}) fs::remove(out / stale);
  io::SaveVolume(volume, out / "map.vdb");
  io::WriteMeshPly(ExtractMesh(volume), out / "mesh.ply");
  PinholeCamera preview_camera;
  RaycastConfig ray;
  ray.max_depth_m = totals.preview_range_m;
  ray.num_threads = static_cast<int>(threads);
  io::WritePng(out / "preview.png", ShadeNormals(Raycast(volume, preview_camera, totals.T_world_preview, ray)));

  const double secs = totals.integrate_seconds;
  if (args.Has("json")) {
    JsonObject json;
    json.Add("frames", totals.frames)
        .Add("frames_without_pose", totals.frames_without_pose)
        .Add("points", totals.points)
        .Add("active_voxels", volume.ActiveVoxelCount())
        .Add("memory_bytes", volume.MemoryBytes())
        .Add("integrate_seconds", secs)
        .Add("frames_per_second", secs > 0 ? totals.frames / secs : 0.0)
        .Add("voxel_updates_per_second", secs > 0 ? totals.voxel_updates / secs : 0.0)
        .Add("out", out.string());
    std::cout << json.str() << "\n";
  } else {
    std::cout << "fused " << totals.frames << " frames (" << totals.points << " points) in " << secs << " s ("
              << (secs > 0 ? totals.frames / secs : 0.0) << " frames/s); " << volume.ActiveVoxelCount()
              << " active voxels, " << volume.MemoryBytes() / (1024.0 * 1024.0) << " MiB\n"
              << "wrote " << (out / "map.vdb").string() << ", mesh.ply, preview.png\n";
  }
  return 0;
}

const bool kRegistered = RegisterCommand({"fuse", "fuse a depth or lidar log into a TSDF map, mesh and preview", Run});

}  // namespace
}  // namespace voxfuse::cli
