#include <voxfuse/stereo/disparity.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>

#include "census.hpp"
#include "large_buffer.hpp"
#include "cv_util.hpp"
#include "opencv_matchers.hpp"
#include "refine.hpp"
#include "sgm.hpp"

#include <algorithm>
#include <cmath>

namespace voxfuse::stereo {

struct DisparityWorkspace::Buffers {
  detail::LargeBuffer<std::uint8_t> cost;
  detail::LargeBuffer<std::int16_t> forward, backward;
  std::size_t cost_cells = 0, forward_cells = 0, backward_cells = 0;
};

namespace {

void Validate(int lw, int lh, int rw, int rh, const DisparityConfig& c) {
  Require(lw > 0 && lh > 0, "disparity: the left image is empty");
  Require(rw > 0 && rh > 0, "disparity: the right image is empty");
  Require(lw == rw && lh == rh, "disparity: left image is " + std::to_string(lw) + "x" + std::to_string(lh) +
                                    ", right image " + std::to_string(rw) + "x" + std::to_string(rh));
  Require(c.num_disparities >= 1 && c.num_disparities <= 1024,
          "disparity: num_disparities must be in 1..1024, got " + std::to_string(c.num_disparities));
  Require(c.uniqueness_percent >= 0 && c.uniqueness_percent <= 99,
          "disparity: uniqueness_percent must be in 0..99, got " + std::to_string(c.uniqueness_percent));
  Require(c.speckle_window_px >= 0, "disparity: speckle_window_px must be >= 0");
  Require(c.speckle_range >= 0 && std::isfinite(c.speckle_range), "disparity: speckle_range must be >= 0");
  ThreadCount(c.num_threads);  // throws on an absurd thread count
  if (c.method == DisparityMethod::kVoxfuse) {
    Require(c.p1 >= 0, "disparity: p1 must be >= 0, got " + std::to_string(c.p1));
    Require(c.p2 >= c.p1 && c.p2 <= 190,
            "disparity: p2 must be in p1..190, got " + std::to_string(c.p2) + " (p1 " + std::to_string(c.p1) + ")");
    Require(std::isfinite(c.p2_gradient_scale), "disparity: p2_gradient_scale must be finite");
    Require(c.median_size == 1 || c.median_size == 3 || c.median_size == 5,
            "disparity: median_size must be 1, 3 or 5, got " + std::to_string(c.median_size));
    const double cells = static_cast<double>(lw) * lh * ((c.num_disparities + 15) / 16 * 16);
    Require(cells <= 2147483648.0, "disparity: cost volume of " + std::to_string(cells) +
                                       " cells (width * height * num_disparities) exceeds 2^31");
  } else {
    Require(c.num_disparities % 16 == 0, "disparity: the OpenCV methods need num_disparities a multiple of 16, got " +
                                             std::to_string(c.num_disparities));
    Require(c.block_size % 2 == 1 && c.block_size >= 1 && c.block_size <= 255,
            "disparity: block_size must be odd and in 1..255, got " + std::to_string(c.block_size));
    if (c.method == DisparityMethod::kOpenCvBm)
      Require(c.block_size >= 5, "disparity: block_size must be >= 5 for BM, got " + std::to_string(c.block_size));
    Require(c.sgbm_p1 >= 0 && c.sgbm_p2 >= 0, "disparity: sgbm_p1 and sgbm_p2 must be >= 0");
  }
}

template <typename T>
T* Ensure(detail::LargeBuffer<T>& buffer, std::size_t& capacity, std::size_t cells) {
  if (cells > capacity) {
    buffer.reset();  // release before allocating the larger one
    capacity = 0;
    buffer = detail::AllocateLarge<T>(cells);
    capacity = cells;
  }
  return buffer.get();
}

DisparityResult Voxfuse(const GreyImage& left, const GreyImage& right, const DisparityConfig& config,
                        DisparityWorkspace::Buffers& work) {
  const int threads = ThreadCount(config.num_threads);
  const std::size_t cells = detail::CostCells(left.width, left.height, config.num_disparities);
  const detail::CostVolume volume = detail::CensusCostVolume(left, right, config.num_disparities, threads,
                                                             Ensure(work.cost, work.cost_cells, cells));
  std::int16_t* forward = Ensure(work.forward, work.forward_cells, cells);
  std::int16_t* backward = threads >= 2 ? Ensure(work.backward, work.backward_cells, cells) : nullptr;
  const detail::AggregatedCosts sums =
      detail::AggregateSgm(volume, left, {config.p1, config.p2, config.p2_gradient_scale}, threads, forward, backward);
  detail::Selection selection = detail::SelectDisparities(sums, volume, config, threads);
  detail::RemoveSpeckles(selection.disparity, selection.state, config.speckle_window_px, config.speckle_range);
  detail::MedianFilter(selection.disparity, selection.state, config.median_size, threads);
  if (config.fill_holes) detail::FillHoles(selection.disparity, selection.state, threads);

  DisparityResult result;
  result.disparity = std::move(selection.disparity);
  result.confidence = std::move(selection.confidence);
  result.status = Image<std::uint8_t>(left.width, left.height);
  for (size_t i = 0; i < result.status.data.size(); ++i) {
    const auto s = selection.state.data[i];
    const PixelStatus status = s == detail::kStateMatched  ? PixelStatus::kMatched
                               : s == detail::kStateFilled ? PixelStatus::kFilled
                                                           : PixelStatus::kNone;
    result.status.data[i] = static_cast<std::uint8_t>(status);
    if (status != PixelStatus::kMatched) result.confidence.data[i] = 0.f;
    if (status == PixelStatus::kNone) result.disparity.data[i] = 0.f;
  }
  return result;
}

}  // namespace

DisparityWorkspace::DisparityWorkspace() : buffers_(std::make_unique<Buffers>()) {}
DisparityWorkspace::~DisparityWorkspace() = default;
DisparityWorkspace::DisparityWorkspace(DisparityWorkspace&&) noexcept = default;
DisparityWorkspace& DisparityWorkspace::operator=(DisparityWorkspace&&) noexcept = default;

std::string MethodName(DisparityMethod method) {
  switch (method) {
    case DisparityMethod::kVoxfuse: return "voxfuse";
    case DisparityMethod::kOpenCvBm: return "bm";
    case DisparityMethod::kOpenCvSgbm: return "sgbm";
  }
  return "unknown";
}

DisparityMethod ParseMethod(const std::string& name) {
  for (auto m : {DisparityMethod::kVoxfuse, DisparityMethod::kOpenCvBm, DisparityMethod::kOpenCvSgbm})
    if (MethodName(m) == name) return m;
  throw Error("unknown disparity method '" + name + "' (expected voxfuse, bm or sgbm)");
}

double DisparityResult::ValidFraction() const {
  if (status.data.empty()) return 0.0;
  const auto none = std::count(status.data.begin(), status.data.end(), static_cast<std::uint8_t>(PixelStatus::kNone));
  return 1.0 - static_cast<double>(none) / static_cast<double>(status.data.size());
}

double DisparityResult::MatchedFraction() const {
  if (status.data.empty()) return 0.0;
  const auto matched =
      std::count(status.data.begin(), status.data.end(), static_cast<std::uint8_t>(PixelStatus::kMatched));
  return static_cast<double>(matched) / static_cast<double>(status.data.size());
}

DisparityResult ComputeDisparity(const GreyImage& left, const GreyImage& right, const DisparityConfig& config,
                                 DisparityWorkspace& workspace) {
  Validate(left.width, left.height, right.width, right.height, config);
  if (config.method == DisparityMethod::kVoxfuse) return Voxfuse(left, right, config, workspace.buffers());
  return detail::OpenCvDisparity(detail::Wrap(left), detail::Wrap(right), config);
}

DisparityResult ComputeDisparity(const GreyImage& left, const GreyImage& right, const DisparityConfig& config) {
  DisparityWorkspace workspace;
  return ComputeDisparity(left, right, config, workspace);
}

DisparityResult ComputeDisparity(const RgbImage& left, const RgbImage& right, const DisparityConfig& config) {
  Validate(left.width, left.height, right.width, right.height, config);
  if (config.method == DisparityMethod::kOpenCvSgbm) {
    // OpenCV's colour order does not matter to SGBM (a per-channel sum): RGB is passed as is.
    return detail::OpenCvDisparity(detail::Wrap(left), detail::Wrap(right), config);
  }
  return ComputeDisparity(ToGrey(left), ToGrey(right), config);
}

}  // namespace voxfuse::stereo
