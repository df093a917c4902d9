// Disparity of a rectified pair: voxfuse's matcher (census costs + semi-global aggregation over 8 paths, left-right
// check, sub-pixel, hole filling) and OpenCV's StereoBM / StereoSGBM behind the same call.
#pragma once

#include <voxfuse/stereo/image.hpp>

#include <cstdint>
#include <memory>
#include <string>

namespace voxfuse::stereo {

enum class DisparityMethod {
  kVoxfuse,     ///< census 9x7 + 8-path semi-global matching (this module's own, the default)
  kOpenCvBm,    ///< cv::StereoBM (grey, block matching)
  kOpenCvSgbm,  ///< cv::StereoSGBM in MODE_HH (full 8-path SGM on Birchfield-Tomasi costs)
};

/// "voxfuse", "bm", "sgbm".
std::string MethodName(DisparityMethod method);
/// Inverse of MethodName. @throw voxfuse::Error naming the text and the valid names.
DisparityMethod ParseMethod(const std::string& name);

/// Settings shared by every method come first; the later groups apply to one method each. Costs of the voxfuse
/// matcher are in census bits (Hamming distance of 9x7 census signatures: 0..62 per pixel).
struct DisparityConfig {
  DisparityMethod method = DisparityMethod::kVoxfuse;
  /// Disparities searched: 0 .. num_disparities - 1 [px] (OpenCV's numDisparities). 1..1024; the OpenCV methods
  /// need a multiple of 16.
  int num_disparities = 64;
  /// 0 = OpenMP's default (voxfuse::ThreadCount). voxfuse: census, costs and selection use them all, the
  /// aggregation at most 2 (its two raster passes); the result does not depend on it. OpenCV methods: passed to
  /// cv::setNumThreads for the call (SGBM's MODE_HH is single-threaded).
  int num_threads = 0;
  /// A pixel's best cost must beat every other (beyond +-1 px) by this percentage, else it has no estimate. 0..99.
  int uniqueness_percent = 10;
  /// Left-right check: the right image's disparity at x - d must agree within this [px]; < 0 disables.
  int lr_max_diff = 1;
  /// Speckle filter: 4-connected regions of disparities that step by at most speckle_range [px] and hold at
  /// most speckle_window_px pixels are removed (OpenCV's filterSpeckles rule). 0 disables. OpenCV methods round
  /// speckle_range to whole pixels.
  int speckle_window_px = 100;
  double speckle_range = 2.0;

  // --- voxfuse matcher (kVoxfuse) ---
  int p1 = 8;   ///< penalty for a 1 px disparity step between neighbours along a path [census bits], >= 0
  int p2 = 96;  ///< penalty for larger steps [census bits], p1 <= p2 <= 190 (aggregated costs stay in 16 bits)
  /// P2 is divided by (1 + |I(p) - I(p - r)| / p2_gradient_scale) along each path (grey levels), never below
  /// p1, so depth steps are cheap across intensity edges, where they usually are. <= 0 keeps p2 constant.
  double p2_gradient_scale = 10.0;
  /// Sub-pixel refinement of the winner: equiangular (V-shaped) fit through the costs at d-1, d, d+1.
  bool subpixel = true;
  int median_size = 3;   ///< median filter over valid neighbours, 1 (off), 3 or 5 [px]
  /// Fills pixels without an estimate (left-right failures, occlusions, low texture) from their row neighbours:
  /// occluded pixels take the farther (smaller) of the nearest valid disparities left and right, which is the
  /// background an occlusion belongs to. Filled pixels get confidence 0 and status kFilled.
  bool fill_holes = true;

  // --- OpenCV matchers (kOpenCvBm, kOpenCvSgbm) ---
  int block_size = 5;  ///< matching block [px], odd; BM needs >= 5
  /// SGBM penalties in OpenCV's units (sums of per-channel cost over the block); 0 = 8 * cn * block_size^2 and
  /// 32 * cn * block_size^2 (cn = image channels), the values OpenCV's documentation recommends.
  int sgbm_p1 = 0;
  int sgbm_p2 = 0;
};

enum class PixelStatus : std::uint8_t {
  kNone = 0,     ///< no estimate (disparity 0)
  kMatched = 1,  ///< matched and passed every check
  kFilled = 2,   ///< no match of its own; value interpolated by hole filling (voxfuse matcher only)
};

struct DisparityResult {
  DisparityImage disparity;  ///< left image [px], 0 = none
  /// Per pixel in [0, 1]: 1 - best / second-best aggregated cost (second-best beyond +-1 px of the winner):
  /// 0 = ambiguous, near 1 = a distinct minimum. 0 where there is no match of its own (none, filled). The OpenCV
  /// methods expose no costs: there it is 1 for every valid pixel.
  Image<float> confidence;
  Image<std::uint8_t> status;  ///< PixelStatus per pixel

  /// Fraction of pixels with a disparity (matched or filled), in [0, 1].
  double ValidFraction() const;
  /// Fraction of pixels matched (not filled), in [0, 1].
  double MatchedFraction() const;
};

/// Scratch memory of the voxfuse matcher (its cost and aggregation volumes: 3 bytes per pixel and disparity, 5
/// with 2+ threads), kept between calls so a sequence of frames allocates and page-faults it once. Grows to the
/// largest frame seen. One workspace per concurrent caller; results do not depend on it.
class DisparityWorkspace {
 public:
  DisparityWorkspace();
  ~DisparityWorkspace();
  DisparityWorkspace(DisparityWorkspace&&) noexcept;
  DisparityWorkspace& operator=(DisparityWorkspace&&) noexcept;
  struct Buffers;  ///< internal: the matcher's volumes
  Buffers& buffers() { return *buffers_; }

 private:
  std::unique_ptr<Buffers> buffers_;
};

/// Disparity of the left image of a rectified grey pair.
/// @throw voxfuse::Error naming the parameter when the images are empty or differ in size, a setting is out of
/// its range (above), or the cost volume (width * height * num_disparities rounded up to 16) exceeds 2^31 cells.
DisparityResult ComputeDisparity(const GreyImage& left, const GreyImage& right, const DisparityConfig& config = {});
/// Same, reusing `workspace`'s memory (for sequences of frames).
DisparityResult ComputeDisparity(const GreyImage& left, const GreyImage& right, const DisparityConfig& config,
                                 DisparityWorkspace& workspace);

/// Same for RGB pairs: voxfuse and BM match the grey images (ToGrey); SGBM matches the three channels (its
/// default penalties then use cn = 3).
DisparityResult ComputeDisparity(const RgbImage& left, const RgbImage& right, const DisparityConfig& config = {});

}  // namespace voxfuse::stereo
