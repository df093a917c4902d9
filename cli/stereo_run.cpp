// The clip readers, the pipeline folders and the run over a clip for `voxfuse stereo` and `voxfuse run`.
#include "stereo_run.hpp"

#include "args.hpp"
#include "json.hpp"
#include "progress.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/mesh.hpp>
#include <voxfuse/fusion/elevation_grids.hpp>
#include <voxfuse/io/atomic_file.hpp>
#include <voxfuse/io/dem_io.hpp>
#include <voxfuse/io/mesh_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>
#include <voxfuse/io/vdb_io.hpp>
#include <voxfuse/registration/trajectory_eval.hpp>
#include <voxfuse/stereo/calibration.hpp>
#include <voxfuse/stereo/disparity_offset.hpp>
#include <voxfuse/stereo/rectification.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

namespace voxfuse::cli {
namespace {

namespace fs = std::filesystem;

/// A clip of rectified grey pairs with optional ground truth (left rectified camera to world).
struct Clip {
  std::vector<fs::path> left, right;
  std::vector<double> times;
  std::vector<Pose> ground_truth;  ///< empty or one per frame
  stereo::RectifiedStereo stereo;
  std::optional<stereo::Rectification> rectification;  ///< EuRoC: raw images are rectified on the fly
};

std::vector<fs::path> Pngs(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(dir.string() + ": no such folder");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".png") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw Error(dir.string() + ": no .png images");
  return files;
}

Clip ReadKitti(const fs::path& dir) {
  Clip clip;
  clip.left = Pngs(dir / "left");
  clip.right = Pngs(dir / "right");
  if (clip.left.size() != clip.right.size())
    throw Error(dir.string() + ": " + std::to_string(clip.left.size()) + " left and " +
                std::to_string(clip.right.size()) + " right images");
  const stereo::GreyImage first = stereo::ReadGrey(clip.left.front());
  clip.stereo = stereo::ReadKittiStereo(dir / "calib.txt", first.width, first.height);
  std::error_code ec;
  if (fs::exists(dir / "poses.txt", ec)) {
    clip.ground_truth = io::ReadKittiTrajectory(dir / "poses.txt").poses;
    if (clip.ground_truth.size() != clip.left.size())
      throw Error((dir / "poses.txt").string() + ": " + std::to_string(clip.ground_truth.size()) + " poses for " +
                  std::to_string(clip.left.size()) + " frames");
  }
  if (fs::exists(dir / "times.txt", ec)) {
    std::ifstream in(dir / "times.txt");
    double t = 0;
    while (in >> t) clip.times.push_back(t);
    if (clip.times.size() != clip.left.size())
      throw Error((dir / "times.txt").string() + ": " + std::to_string(clip.times.size()) + " times for " +
                  std::to_string(clip.left.size()) + " frames");
  } else {
    for (size_t i = 0; i < clip.left.size(); ++i) clip.times.push_back(0.1 * static_cast<double>(i));  // 10 Hz
  }
  return clip;
}

/// EuRoC ground truth at the cam0 timestamps ("t_ns,px,py,pz,qw,qx,qy,qz", the ORB-SLAM3 left-camera file):
/// position of cam0 in the world and R(q) = R_cam0_world (see the data's SOURCE.md).
std::vector<std::pair<long long, Pose>> ReadEurocGroundTruth(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw Error(file.string() + ": cannot open");
  std::vector<std::pair<long long, Pose>> out;
  std::string line;
  size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream s(line);
    double t = 0, px = 0, py = 0, pz = 0, qw = 0, qx = 0, qy = 0, qz = 0;
    if (!(s >> t >> px >> py >> pz >> qw >> qx >> qy >> qz))
      throw Error(file.string() + ":" + std::to_string(number) + ": expected 8 numbers");
    Pose T = Pose::Identity();
    T.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix().transpose();
    T.translation() = Eigen::Vector3d(px, py, pz);
    out.emplace_back(static_cast<long long>(std::llround(t)), T);
  }
  return out;
}

Clip ReadEuroc(const fs::path& dir) {
  Clip clip;
  const fs::path mav0 = fs::exists(dir / "mav0") ? dir / "mav0" : dir;
  clip.left = Pngs(mav0 / "cam0" / "data");
  clip.right = Pngs(mav0 / "cam1" / "data");
  if (clip.left.size() != clip.right.size()) throw Error(mav0.string() + ": cam0 and cam1 differ in image count");
  clip.rectification = stereo::ComputeRectification(stereo::ReadEurocStereo(mav0));
  clip.stereo = clip.rectification->rectified;
  std::vector<long long> stamps;
  for (const auto& f : clip.left) {
    stamps.push_back(std::stoll(f.stem().string()));
    clip.times.push_back(1e-9 * static_cast<double>(stamps.back()));
  }
  std::error_code ec;
  const fs::path gt_dir = dir / "groundtruth";
  if (fs::is_directory(gt_dir, ec)) {
    for (const auto& e : fs::directory_iterator(gt_dir)) {
      if (e.path().extension() != ".txt" && e.path().extension() != ".csv") continue;
      const auto gt = ReadEurocGroundTruth(e.path());
      // The rectified left camera is cam0 turned by R_left: T_world_rect = T_world_cam0 * R_left^T.
      Pose R_cam0_rect = Pose::Identity();
      R_cam0_rect.linear() = clip.rectification->R_left.transpose();
      for (long long t : stamps) {
        auto it = std::find_if(gt.begin(), gt.end(), [&](const auto& g) { return std::llabs(g.first - t) < 1000000; });
        if (it == gt.end()) {
          clip.ground_truth.clear();
          break;
        }
        clip.ground_truth.push_back(it->second * R_cam0_rect);
      }
      break;
    }
  }
  return clip;
}

struct Metrics {
  double path_m = 0, end_error_m = 0, drift_percent = 0, ate_rmse_m = 0, max_translation_m = 0, max_rotation_deg = 0;
};

/// Estimate against ground truth re-based on its first pose (the estimate starts at identity).
Metrics Evaluate(const std::vector<Pose>& est, const std::vector<Pose>& gt_raw) {
  Metrics m;
  std::vector<Pose> gt;
  for (const Pose& g : gt_raw) gt.push_back(gt_raw.front().inverse() * g);
  for (size_t i = 1; i < gt.size(); ++i) m.path_m += (gt[i].translation() - gt[i - 1].translation()).norm();
  for (size_t i = 0; i < gt.size(); ++i) {
    const Pose e = gt[i].inverse() * est[i];
    m.max_translation_m = std::max(m.max_translation_m, e.translation().norm());
    m.max_rotation_deg = std::max(m.max_rotation_deg, Eigen::AngleAxisd(e.rotation()).angle() * 180.0 / M_PI);
  }
  m.end_error_m = (est.back().translation() - gt.back().translation()).norm();
  m.drift_percent = m.path_m > 0 ? 100.0 * m.end_error_m / m.path_m : 0.0;
  if (gt.size() >= 3) m.ate_rmse_m = EvaluateTrajectory(est, gt).ate_rmse_m;
  return m;
}

JsonObject ToJson(const stereo::FigureOfMerit& merit) {
  JsonObject o;
  for (const auto& v : merit.values()) {
    using Kind = stereo::FigureOfMerit::Value::Kind;
    if (v.kind == Kind::kReal)
      o.Add(v.key, v.real);
    else if (v.kind == Kind::kInteger)
      o.Add(v.key, v.integer);
    else
      o.Add(v.key, v.flag);
  }
  return o;
}

// --disparity-offset: KITTI's images come rectified by a calibration this tool cannot check; a small relative yaw
// it missed offsets every disparity (kitti01: ~0.9 px, bench/stereo/RESULTS.md), which the first frames' motion
// measures. EuRoC is rectified here with zero-disparity principal points: nothing to measure.
std::optional<stereo::DisparityOffsetEstimate> ApplyDisparityOffset(const std::string& mode, bool kitti, size_t count,
                                                                    Clip& clip) {
  if (mode == "file") return std::nullopt;
  if (mode != "auto") {
    char* end = nullptr;
    const double value = std::strtod(mode.c_str(), &end);
    if (end == mode.c_str() || *end != '\0' || !std::isfinite(value) || std::abs(value) > 64)
      throw UsageError("--disparity-offset must be auto, file or a number of pixels in [-64, 64], got '" + mode + "'");
    clip.stereo.disparity_offset_px = value;
    return std::nullopt;
  }
  if (!kitti || count < 2) return std::nullopt;
  std::vector<stereo::GreyImage> left, right;
  const size_t frames = std::min(count, static_cast<size_t>(stereo::DisparityOffsetConfig().max_frames));
  for (size_t i = 0; i < frames; ++i) {
    left.push_back(stereo::ReadGrey(clip.left[i]));
    right.push_back(stereo::ReadGrey(clip.right[i]));
  }
  const stereo::DisparityOffsetEstimate e = stereo::EstimateDisparityOffset(left, right, clip.stereo);
  if (e.observable) clip.stereo.disparity_offset_px = e.offset_px;
  return e;
}

}  // namespace

std::vector<fs::path> PipelineFolders() {
  std::vector<fs::path> folders;
  if (const char* env = std::getenv("VOXFUSE_PIPELINES_DIR"); env && *env) folders.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) folders.push_back(exe.parent_path().parent_path() / VOXFUSE_INSTALL_PIPELINES);
  folders.emplace_back(VOXFUSE_SOURCE_PIPELINES);
  return folders;
}

fs::path ResolvePipeline(const std::string& name, const std::string& option) {
  std::error_code ec;
  const bool is_path = name.find('/') != std::string::npos ||
                       (name.size() > 5 && (name.substr(name.size() - 5) == ".yaml" || name.substr(name.size() - 4) == ".yml"));
  if (is_path) {
    if (!fs::is_regular_file(name, ec)) throw UsageError("--" + option + " '" + name + "': no such pipeline file");
    return name;
  }
  std::vector<std::string> shipped;
  for (const fs::path& folder : PipelineFolders()) {
    if (!fs::is_directory(folder, ec)) continue;
    if (fs::is_regular_file(folder / (name + ".yaml"), ec)) return folder / (name + ".yaml");
    for (const auto& e : fs::directory_iterator(folder, ec))
      if (e.path().extension() == ".yaml") shipped.push_back(e.path().stem().string());
    if (!shipped.empty()) {
      std::sort(shipped.begin(), shipped.end());
      std::string list;
      for (size_t i = 0; i < shipped.size(); ++i) list += (i ? ", " : "") + shipped[i];
      throw UsageError("--" + option + " '" + name + "' is not available; this build has " + list + " (in " +
                       folder.string() + ") or give a pipeline file");
    }
  }
  std::string searched;
  for (const fs::path& folder : PipelineFolders()) searched += " " + folder.string();
  throw UsageError("--" + option + " '" + name + "': no pipeline folder found (searched" + searched +
                   "; set VOXFUSE_PIPELINES_DIR)");
}

std::vector<OptionSpec> ClipOptionSpecs() {
  return {{"kitti", "KITTI-layout clip: left/, right/ (rectified PNGs), calib.txt, optional poses.txt, times.txt",
           true, false, ""},
          {"euroc", "EuRoC folder (mav0/cam0, mav0/cam1 with sensor.yaml; optional groundtruth/*.txt)", true, false,
           ""},
          {"out", "output folder: poses.txt, trajectory.txt, map.vdb, mesh.ply, fom.jsonl, and dem.tif + hillshade.png "
                  "when the pipeline has an elevation stage",
           true, false, ""},
          {"frames", "use at most this many frames (0 = all)", true, false, "0"},
          {"disparity-offset", "cx_right - cx_left [px]: auto (KITTI: measured from the first 10 frames' motion, "
                               "stereo/disparity_offset.hpp; EuRoC: 0), file (the calibration's) or a number",
           true, false, "auto"},
          {"threads", "threads (0 = all cores); results do not depend on it", true, false, "0"},
          {"json", "print the summary as one JSON object", false, false, ""}};
}

void ReadClipOptions(const Args& args, StereoRunOptions& options) {
  if (args.Has("kitti") == args.Has("euroc")) throw UsageError("give exactly one of --kitti, --euroc");
  if (args.Has("kitti"))
    options.kitti = args.Get("kitti");
  else
    options.euroc = args.Get("euroc");
  options.out = args.Get("out");
  options.frames = args.GetInt("frames");
  if (options.frames < 0) throw UsageError("--frames must be >= 0");
  const long threads = args.GetInt("threads");
  if (threads < 0 || threads > 1024) throw UsageError("--threads must be in 0..1024");
  options.threads = static_cast<int>(threads);
  options.disparity_offset = args.Get("disparity-offset");
  options.json = args.Has("json");
}

int RunStereoPipeline(const StereoRunOptions& options) {
  const bool kitti = !options.kitti.empty();
  const stereo::PipelineSpec spec = stereo::ReadPipelineFile(options.pipeline_file, kitti ? "kitti" : "euroc");
  {
    // The file's errors before any work on the clip: built once on a nominal rig (the stages only check it).
    stereo::RectifiedStereo nominal;
    nominal.baseline = 0.5;
    stereo::Pipeline check(spec, nominal, options.threads, options.overrides);
  }
  PrepareOutputDir(options.out);
  Clip clip = kitti ? ReadKitti(options.kitti) : ReadEuroc(options.euroc);
  size_t count = clip.left.size();
  if (options.frames > 0) count = std::min(count, static_cast<size_t>(options.frames));
  const auto offset_start = std::chrono::steady_clock::now();
  const std::optional<stereo::DisparityOffsetEstimate> offset =
      ApplyDisparityOffset(options.disparity_offset, kitti, count, clip);
  const double offset_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - offset_start).count();
  stereo::Pipeline pipeline(spec, clip.stereo, options.threads, options.overrides);
  const fs::path& out = options.out;
  const Volume& volume = pipeline.volume();
  io::Trajectory trajectory;
  std::ostringstream fom;
  size_t lost = 0;
  double seconds_compute = 0;
  ProgressBar progress(pipeline.name(), count);
  const auto start = std::chrono::steady_clock::now();
  for (size_t i = 0; i < count; ++i) {
    stereo::GreyImage left = stereo::ReadGrey(clip.left[i]), right = stereo::ReadGrey(clip.right[i]);
    if (clip.rectification) std::tie(left, right) = stereo::RectifyPair(*clip.rectification, left, right);
    const stereo::Pipeline::Frame f = pipeline.AddFrame(left, right);
    seconds_compute += f.seconds;
    lost += f.tracked ? 0 : 1;
    trajectory.timestamps.push_back(clip.times[i]);
    trajectory.poses.push_back(f.T_world_camera);
    JsonObject line;
    line.Add("frame", i).Add("tracked", f.tracked);
    for (const auto& m : f.merits) line.Add(m.stage, ToJson(m.merit));
    fom << line.str() << "\n";
    progress.Update(i + 1);
  }
  progress.Finish();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() + offset_seconds;
  io::WriteKittiTrajectory(out / "poses.txt", trajectory);
  io::WriteTumTrajectory(out / "trajectory.txt", trajectory);
  io::WriteFileAtomically(out / "fom.jsonl", fom.str());
  io::SaveVolume(volume, out / "map.vdb");
  io::WriteMeshPly(ExtractMesh(volume), out / "mesh.ply");
  const ElevationMap* dem = pipeline.elevation_map();
  if (dem && !dem->empty()) {
    const io::DemRaster raster = io::DemRasterFromGrids(ElevationMapToGrids(*dem));
    io::WriteDemGeoTiff(out / "dem.tif", raster);
    io::WriteHillshadePng(out / "hillshade.png", raster);
  }

  JsonObject json;
  json.Add("pipeline", pipeline.name())
      .Add("pipeline_file", options.pipeline_file.string())
      .Add("frames", count)
      .Add("lost_frames", lost)
      .Add("seconds_per_frame", seconds / static_cast<double>(count))
      .Add("compute_seconds_per_frame", seconds_compute / static_cast<double>(count))
      .Add("voxel_size_m", pipeline.voxel_size_m())
      .Add("dem_cells", dem ? dem->size() : 0)
      .Add("disparity_offset_px", clip.stereo.disparity_offset_px)
      .Add("disparity_offset_measured", offset.has_value() && offset->observable)
      .Add("active_voxels", volume.ActiveVoxelCount());
  if (offset) json.Add("disparity_offset_sigma_px", offset->sigma_px).Add("disparity_offset_seconds", offset_seconds);
  std::optional<Metrics> m;
  if (clip.ground_truth.size() >= clip.left.size()) {
    m = Evaluate(trajectory.poses, std::vector<Pose>(clip.ground_truth.begin(), clip.ground_truth.begin() + count));
    json.Add("path_length_m", m->path_m)
        .Add("end_point_error_m", m->end_error_m)
        .Add("drift_percent", m->drift_percent)
        .Add("ate_rmse_m", m->ate_rmse_m)
        .Add("max_translation_error_m", m->max_translation_m)
        .Add("max_rotation_error_deg", m->max_rotation_deg);
  }
  if (options.json) {
    std::cout << json.str() << "\n";
  } else {
    std::cout << pipeline.name() << ": " << count << " frames, " << lost << " lost, "
              << seconds / static_cast<double>(count) << " s per frame; wrote " << out.string() << "\n";
    if (m)
      std::cout << "drift " << m->drift_percent << " % of " << m->path_m << " m, ATE " << m->ate_rmse_m << " m\n";
  }
  return 0;
}

}  // namespace voxfuse::cli
