// voxfuse stereo --kitti DIR | --euroc DIR --pipeline NAME --out DIR: stereo odometry and mapping of a clip. NAME
// is one of the shipped pipeline files (pipelines/NAME.yaml) or a file; the options override its parameters.
#include "args.hpp"
#include "command.hpp"
#include "stereo_run.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace voxfuse::cli {
namespace {

constexpr const char* kSdfPipeline = "SdfTrackingFromStereo";
constexpr const char* kIcpPipeline = "DenseRegistrationFromStereo";
constexpr const char* kFeaturePipeline = "ReconstructionFromStereo";
constexpr const char* kWindowPipeline = "EstimationFromStereo";
constexpr const char* kBundlePipeline = "AdjustmentFromStereo";
constexpr const char* kRegistrationPipeline = "RegistrationFromStereo";
constexpr const char* kSparsePipeline = "SparseRegistrationFromStereo";

int Run(const std::vector<std::string>& raw) {
  std::vector<OptionSpec> specs = ClipOptionSpecs();
  const std::vector<OptionSpec> own = {
      {"pipeline", std::string(kSdfPipeline) + " (each frame's stereo depth registered to the volume with the "
                                               "SDF tracker, then fused) or " + kIcpPipeline +
                       " (point-to-plane ICP between consecutive stereo clouds, then fused) or " +
                       kFeaturePipeline + " (ORB features, PnP RANSAC between consecutive left images, then fused) or " +
                       kWindowPipeline + " (the same + least squares over the last 5 poses from 3D-3D pairs) or " +
               kBundlePipeline + " (the same front end + bundle adjustment of the last 5 poses and "
                                 "their tracked points) or " +
                       kRegistrationPipeline + " (Harris 3D + SHOT + matching + RANSAC, then ICP) or " +
                       kSparsePipeline + " (Harris 3D keypoints, ICP between the keypoint clouds): the shipped "
                       "pipelines/NAME.yaml; or a pipeline file",
       true, false, kSdfPipeline},
      {"voxel", "voxel size [m] (default 0.1 for KITTI, 0.02 for EuRoC)", true, false, ""},
      {"trunc", "truncation [m] (default 4 voxels)", true, false, ""},
      {"max-disparity", "disparities 0..N-1 are searched (default 128 KITTI, 64 EuRoC)", true, false, ""},
      {"max-depth", "stereo depth beyond this is not used [m] (default 40 KITTI, 6 EuRoC)", true, false, ""},
      {"stride", "registration uses every n-th matched pixel in u and v (default 4 SDF tracker, 2 ICP)", true,
       false, ""},
      {"icp-voxel", "ICP (and the keypoint pipelines' clouds): voxel-downsampled to this [m] (default 2 voxels)", true, false, ""},
      {"icp-objective", "ICP residual: plane (point-to-plane), symmetric or gicp (plane-to-plane)", true, false,
       "plane"},
      {"max-registration-depth", "pixels beyond this are fused but not registered [m] (default 25 KITTI)",
       true, false, ""},
      {"coarse-scale", "the coarse twin volume's voxels are this many times larger (<= 1: none)", true, false,
       "2"},
      {"coarse-bootstrap-only", "track the coarse volume only without a motion model (default: every frame)",
       false, false, ""}};
  specs.insert(specs.end(), own.begin(), own.end());
  Args args("voxfuse stereo (--kitti DIR | --euroc DIR) --pipeline NAME --out DIR [--frames N] [--voxel M] [--trunc M]\n"
            "               [--max-disparity N] [--max-depth M] [--threads N] [--json]",
            specs, raw);
  if (args.help()) {
    std::cout << "Stereo odometry and mapping of a clip of stereo pairs. Pipeline " << kSdfPipeline << ": disparity\n"
              << "(census + 8-path SGM), depth of the matched pixels, registration of each frame to the TSDF volume\n"
                 "(point-to-SDF, a 2x coarser twin volume first, constant-velocity prediction), fusion with\n"
                 "inverse-variance weights (sigma_z = z^2 sigma_d / (f b)). Every pipeline is a file (pipelines/NAME.yaml,\n"
                 "run as `voxfuse run`); the options below override its parameters. Writes poses.txt (KITTI, row 0 =\n"
                 "identity, left camera to world), trajectory.txt (TUM), map.vdb, mesh.ply and fom.jsonl (per frame:\n"
                 "the figures of merit of each stage). With ground truth, reports the end-point drift in % of the\n"
                 "path length and the ATE.\n\n"
              << args.HelpText();
    return 0;
  }
  StereoRunOptions options;
  ReadClipOptions(args, options);
  options.pipeline_file = ResolvePipeline(args.Get("pipeline"), "pipeline");
  // Each option overrides the parameter of that name in the sections (map, stages) of the file that list it.
  auto& o = options.overrides;
  const auto set = [&](const std::string& section, const std::string& key, const std::string& value) {
    o.push_back({section, key, value});
  };
  if (args.Has("voxel")) {
    const double voxel = args.GetPositive("voxel");
    if (voxel < 1e-3 || voxel > 10) throw UsageError("--voxel must be in [0.001, 10]");
    set("map", "voxel_size_m", args.Get("voxel"));
  }
  if (args.Has("trunc")) {
    const double trunc = args.GetPositive("trunc");
    if (args.Has("voxel") && trunc < args.GetPositive("voxel")) throw UsageError("--trunc must be at least --voxel");
    set("map", "truncation_m", args.Get("trunc"));
  }
  if (args.Has("max-disparity")) {
    const long d = args.GetInt("max-disparity");
    if (d < 2 || d > 1024) throw UsageError("--max-disparity must be in 2..1024");
    set("", "num_disparities", std::to_string(d));
  }
  if (args.Has("max-depth")) args.GetPositive("max-depth"), set("", "max_depth_m", args.Get("max-depth"));
  if (args.Has("max-registration-depth"))
    args.GetPositive("max-registration-depth"), set("", "max_registration_depth_m", args.Get("max-registration-depth"));
  if (args.Has("stride")) {
    const long stride = args.GetInt("stride");
    if (stride < 1 || stride > 64) throw UsageError("--stride must be in 1..64");
    set("", "pixel_stride", std::to_string(stride));
  }
  if (args.Has("icp-voxel")) args.GetPositive("icp-voxel"), set("", "cloud_voxel_m", args.Get("icp-voxel"));
  if (args.Has("icp-objective")) {
    const std::string objective = args.Get("icp-objective");
    if (objective != "plane" && objective != "symmetric" && objective != "gicp")
      throw UsageError("--icp-objective must be plane, symmetric or gicp, got '" + objective + "'");
    set("", "objective", objective);
  }
  if (args.Has("coarse-scale")) {
    const double scale = args.GetDouble("coarse-scale");
    if (!std::isfinite(scale) || scale > 64) throw UsageError("--coarse-scale must be finite and at most 64");
    set("", "coarse_scale", std::to_string(std::max(scale, 0.0)));
  }
  if (args.Has("coarse-bootstrap-only")) set("", "coarse_every_frame", "false");
  return RunStereoPipeline(options);
}

const bool kRegistered = RegisterCommand({"stereo", "stereo odometry and mapping of a KITTI or EuRoC clip", Run});

}  // namespace
}  // namespace voxfuse::cli
