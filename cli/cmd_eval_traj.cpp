// voxfuse eval-traj: ATE and RPE of an estimated trajectory against ground truth (TUM or KITTI files).
#include "args.hpp"
#include "command.hpp"
#include "json.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/io/trajectory_io.hpp>
#include <voxfuse/registration/trajectory_eval.hpp>

#include <fstream>
#include <iostream>
#include <sstream>

namespace voxfuse::cli {
namespace {

/// "tum" when the first data line holds 8 numbers, "kitti" for 12.
std::string DetectFormat(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw Error(file + ": cannot open trajectory file");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    int count = 0;
    double v;
    while (s >> v) ++count;
    if (count == 8) return "tum";
    if (count == 12) return "kitti";
    if (count == 0) continue;
    throw Error(file + ": neither TUM (8 numbers per line) nor KITTI (12 numbers per line)");
  }
  throw Error(file + ": no poses in trajectory file");
}

io::Trajectory Read(const std::string& file, const std::string& format) {
  const std::string f = format == "auto" ? DetectFormat(file) : format;
  if (f == "tum") return io::ReadTumTrajectory(file);
  if (f == "kitti") return io::ReadKittiTrajectory(file);
  throw UsageError("--format must be auto, tum or kitti");
}

int Run(const std::vector<std::string>& raw) {
  Args args("voxfuse eval-traj --est FILE --gt FILE [--format auto|tum|kitti] [--delta N] [--max-dt S] [--json]",
            {{"est", "estimated trajectory (TUM or KITTI format)", true, false, ""},
             {"gt", "ground-truth trajectory (TUM or KITTI format)", true, false, ""},
             {"format", "file format of both files", true, false, "auto"},
             {"delta", "frame delta of the relative pose error", true, false, "1"},
             {"max-dt", "TUM: largest timestamp difference when associating poses [s]", true, false, "0.02"},
             {"json", "print one JSON object", false, false, ""}},
            raw);
  if (args.help()) {
    std::cout << "Absolute trajectory error (RMSE after a least-squares rigid alignment, no scale, as in the TUM\n"
                 "RGB-D benchmark) and relative pose error over --delta frames. TUM files are associated by\n"
                 "timestamp, KITTI files (no timestamps) by line.\n\n"
              << args.HelpText();
    return 0;
  }
  const long delta = args.GetInt("delta");
  if (delta < 1) throw UsageError("--delta must be >= 1");
  const double max_dt = args.GetPositive("max-dt");
  const io::Trajectory est = Read(args.Get("est"), args.Get("format"));
  const io::Trajectory gt = Read(args.Get("gt"), args.Get("format"));
  std::vector<Pose> e, g;
  const bool by_time = DetectFormat(args.Get("est")) == "tum" && DetectFormat(args.Get("gt")) == "tum";
  if (by_time) {
    for (const auto& [i, j] : AssociateTimestamps(est.timestamps, gt.timestamps, max_dt)) {
      e.push_back(est.poses[i]);
      g.push_back(gt.poses[j]);
    }
  } else {
    for (size_t i = 0; i < std::min(est.size(), gt.size()); ++i) {
      e.push_back(est.poses[i]);
      g.push_back(gt.poses[i]);
    }
  }
  if (e.size() < 3) throw Error(args.Get("est") + ": fewer than 3 poses could be associated with " + args.Get("gt"));
  // Most of the estimate must be compared, or the errors describe a few poses and look like a result.
  if (2 * e.size() < est.size())
    throw Error(args.Get("est") + ": only " + std::to_string(e.size()) + " of its " + std::to_string(est.size()) +
                " poses have a ground-truth pose in " + args.Get("gt") + " (" + std::to_string(gt.size()) +
                (by_time ? " poses, matched by timestamp within --max-dt)" : " poses, matched by line)"));
  if (static_cast<size_t>(delta) >= e.size())
    throw UsageError("--delta " + std::to_string(delta) + " must be smaller than the " + std::to_string(e.size()) +
                     " compared poses");
  const TrajectoryErrors r = EvaluateTrajectory(e, g, static_cast<int>(delta));
  if (args.Has("json")) {
    JsonObject json;
    json.Add("pairs", r.pairs)
        .Add("estimated_poses", est.size())
        .Add("ground_truth_poses", gt.size())
        .Add("ate_rmse_m", r.ate_rmse_m)
        .Add("ate_mean_m", r.ate_mean_m)
        .Add("ate_max_m", r.ate_max_m)
        .Add("rpe_delta", static_cast<long long>(r.rpe_delta))
        .Add("rpe_trans_rmse_m", r.rpe_trans_rmse_m)
        .Add("rpe_rot_rmse_deg", r.rpe_rot_rmse_deg)
        .Add("T_gt_est", r.T_gt_est);
    std::cout << json.str() << "\n";
  } else {
    std::cout << "poses compared: " << r.pairs << " (estimate " << est.size() << ", ground truth " << gt.size()
              << ")\nATE RMSE: " << r.ate_rmse_m * 100 << " cm (mean " << r.ate_mean_m * 100 << " cm, max "
              << r.ate_max_m * 100 << " cm)\nRPE over " << r.rpe_delta << " frame(s): " << r.rpe_trans_rmse_m * 100
              << " cm, " << r.rpe_rot_rmse_deg << " deg (RMSE)\n";
  }
  return 0;
}

const bool kRegistered = RegisterCommand({"eval-traj", "ATE / RPE of a trajectory against ground truth", Run});

}  // namespace
}  // namespace voxfuse::cli
