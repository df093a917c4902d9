// voxfuse disparity --left L.png --right R.png --max-disparity N --out D.png: disparity of a rectified pair.
#include "args.hpp"
#include "command.hpp"
#include "json.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/io/image_io.hpp>
#include <voxfuse/stereo/disparity.hpp>
#include <voxfuse/stereo/evaluation.hpp>
#include <voxfuse/stereo/image.hpp>

#include <chrono>
#include <filesystem>
#include <iostream>

namespace voxfuse::cli {
namespace {

namespace fs = std::filesystem;

RgbImage ReadImage(const Args& args, const std::string& option) {
  const fs::path file = args.Get(option);
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw UsageError("--" + option + ": no such file " + file.string());
  return io::ReadRgb(file);
}

int Run(const std::vector<std::string>& raw) {
  Args args("voxfuse disparity --left L.png --right R.png --max-disparity N --out D.png [--method voxfuse|bm|sgbm]\n"
            "                  [--threads N] [--gt GT.png --gt-scale S] [--json]",
            {{"left", "left image of a rectified pair (any 8-bit image)", true, false, ""},
             {"right", "right image, same size", true, false, ""},
             {"max-disparity", "disparities 0..N-1 px are searched (bm and sgbm: a multiple of 16)", true, false, ""},
             {"method", "voxfuse (census + 8-path SGM), bm (OpenCV StereoBM) or sgbm (OpenCV StereoSGBM)", true,
              false, "voxfuse"},
             {"out", "16-bit PNG of disparity x 256 (0 = none)", true, false, ""},
             {"threads", "OpenMP threads, 0 = all", true, false, "0"},
             {"gt", "ground-truth disparity PNG (0 = unknown) to score against", true, false, ""},
             {"gt-scale", "ground-truth value per pixel of disparity (4 for Middlebury 2003, 256 for KITTI)", true,
              false, "256"},
             {"json", "print one JSON object", false, false, ""}},
            raw);
  if (args.help()) {
    std::cout << "Disparity of the left image of a rectified pair. The default matcher: 9x7 census costs, semi-global\n"
                 "aggregation over 8 paths, uniqueness and left-right checks, sub-pixel parabola, speckle and median\n"
                 "filters, hole filling along rows. With --gt, reports bad-2 and bad-1 (pixels with ground truth and\n"
                 "no estimate or an error above 2 / 1 px).\n\n"
              << args.HelpText();
    return 0;
  }
  stereo::DisparityConfig config;
  try {
    config.method = stereo::ParseMethod(args.Get("method"));
  } catch (const Error&) {
    throw UsageError("--method must be voxfuse, bm or sgbm, got '" + args.Get("method") + "'");
  }
  const long max_disparity = args.GetInt("max-disparity");
  if (max_disparity < 1 || max_disparity > 1024)
    throw UsageError("--max-disparity must be in 1..1024, got " + std::to_string(max_disparity));
  if (config.method != stereo::DisparityMethod::kVoxfuse && max_disparity % 16 != 0)
    throw UsageError("--max-disparity must be a multiple of 16 for --method " + args.Get("method") + ", got " +
                     std::to_string(max_disparity));
  config.num_disparities = static_cast<int>(max_disparity);
  config.num_threads = static_cast<int>(args.GetInt("threads"));
  const fs::path out = args.Get("out");
  if (out.extension() != ".png") throw UsageError("--out must name a .png file, got " + out.string());
  // Before any work: a missing output folder would otherwise be found only after matching.
  const fs::path out_dir = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  std::error_code ec;
  if (!fs::is_directory(out_dir, ec))
    throw Error(out.string() + ": the output folder " + out_dir.string() + " does not exist");
  if (args.Has("gt-scale") && !args.Has("gt")) throw UsageError("--gt-scale needs --gt");
  const double gt_scale = args.GetPositive("gt-scale");

  const RgbImage left = ReadImage(args, "left"), right = ReadImage(args, "right");
  if (left.width != right.width || left.height != right.height)
    throw UsageError("--left is " + std::to_string(left.width) + "x" + std::to_string(left.height) + " px but --right " +
                     std::to_string(right.width) + "x" + std::to_string(right.height) + " px (a rectified pair has one size)");
  std::optional<stereo::DisparityImage> gt;
  if (args.Has("gt")) {
    gt = stereo::ReadDisparityPng(args.Get("gt"), gt_scale);
    if (gt->width != left.width || gt->height != left.height)
      throw UsageError("--gt is " + std::to_string(gt->width) + "x" + std::to_string(gt->height) +
                       " px, the images " + std::to_string(left.width) + "x" + std::to_string(left.height));
  }
  const auto start = std::chrono::steady_clock::now();
  const stereo::DisparityResult result = stereo::ComputeDisparity(left, right, config);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  stereo::WriteDisparityPng(out, result.disparity, 256.0);

  JsonObject json;
  json.Add("method", stereo::MethodName(config.method))
      .Add("width", left.width)
      .Add("height", left.height)
      .Add("max_disparity", config.num_disparities)
      .Add("seconds", seconds)
      .Add("valid_fraction", result.ValidFraction())
      .Add("matched_fraction", result.MatchedFraction());
  if (gt) {
    const auto bad2 = stereo::EvaluateDisparity(result.disparity, *gt, 2.0);
    const auto bad1 = stereo::EvaluateDisparity(result.disparity, *gt, 1.0);
    json.Add("gt_pixels", bad2.gt_pixels).Add("bad2", bad2.BadRate()).Add("bad1", bad1.BadRate());
  }
  if (args.Has("json")) {
    std::cout << json.str() << "\n";
  } else {
    std::cout << "wrote " << out.string() << ": " << stereo::MethodName(config.method) << ", " << left.width << "x"
              << left.height << ", " << 100.0 * result.ValidFraction() << " % with a disparity ("
              << 100.0 * result.MatchedFraction() << " % matched) in " << seconds << " s\n";
    if (gt) {
      const auto bad2 = stereo::EvaluateDisparity(result.disparity, *gt, 2.0);
      std::cout << "bad-2 " << 100.0 * bad2.BadRate() << " % of " << bad2.gt_pixels << " ground-truth pixels\n";
    }
  }
  return 0;
}

const bool kRegistered = RegisterCommand({"disparity", "disparity map of a rectified stereo pair", Run});

}  // namespace
}  // namespace voxfuse::cli
