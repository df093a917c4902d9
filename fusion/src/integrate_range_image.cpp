#include <voxfuse/fusion/integrate_range_image.hpp>

#include <voxfuse/core/error.hpp>

#include <cmath>
#include <string>

#include "common.hpp"
#include "range_image.hpp"
#include "range_image_fuse.hpp"

namespace voxfuse {

namespace {

void Validate(const Volume& volume, const LidarRangeImage& image, const Pose& T_world_sensor,
              const ScanIntegrationConfig& config) {
  const std::string fn = "IntegrateRangeImage";
  fusion_detail::ValidateCommon(fn, volume, T_world_sensor, config.min_range_m, config.max_range_m,
                                config.max_weight, config.num_threads, "range");
  Require(image.rows >= 1 && image.cols >= 1 && image.rows < 32768 && image.cols < (1 << 24),
          fn + ": need 1 <= rows < 32768 and 1 <= cols < 2^24, got " + std::to_string(image.rows) + "x" +
              std::to_string(image.cols));
  const size_t bins = static_cast<size_t>(image.rows) * image.cols;
  Require(image.range_m.size() == bins, fn + ": range_m has " + std::to_string(image.range_m.size()) +
                                            " values for a " + std::to_string(image.rows) + "x" +
                                            std::to_string(image.cols) + " image");
  Require(image.beam_elevation_deg.size() == static_cast<size_t>(image.rows),
          fn + ": need one beam elevation per row, got " + std::to_string(image.beam_elevation_deg.size()) +
              " for " + std::to_string(image.rows) + " rows");
  for (double e : image.beam_elevation_deg)
    Require(std::isfinite(e) && e > -90.0 && e < 90.0,
            fn + ": beam elevations must lie in (-90, 90) deg, got " + std::to_string(e));
  const auto& el = image.beam_elevation_deg;
  bool up = true, down = true;
  for (size_t r = 1; r < el.size(); ++r) up = up && el[r] > el[r - 1], down = down && el[r] < el[r - 1];
  Require(up || down, fn + ": beam elevations must be strictly increasing or strictly decreasing");
  Require(std::isfinite(image.azimuth_start_deg) && std::isfinite(image.azimuth_step_deg),
          fn + ": azimuth start and step must be finite");
  Require(std::abs(image.azimuth_step_deg) * image.cols <= 360.0 * (1.0 + 1e-6),
          fn + ": the columns span more than 360 degrees (" + std::to_string(image.cols) + " x " +
              std::to_string(image.azimuth_step_deg) + " deg)");
  Require(!config.integrate_color || image.colors.size() == bins,
          fn + ": integrate_color needs rows * cols colours, got " + std::to_string(image.colors.size()));
}

}  // namespace

IntegrationStats IntegrateRangeImage(Volume& volume, const LidarRangeImage& image, const Pose& T_world_sensor,
                                     const ScanIntegrationConfig& config) {
  Validate(volume, image, T_world_sensor, config);
  constexpr double kDeg = M_PI / 180.0;
  const int rows = image.rows, cols = image.cols;
  const double step_deg = image.azimuth_step_deg != 0.0 ? image.azimuth_step_deg : 360.0 / cols;
  fusion_detail::SphericalImage img;
  img.rows = rows, img.cols = cols;
  // Internal rows run upwards in elevation.
  const bool flip = rows > 1 && image.beam_elevation_deg[0] > image.beam_elevation_deg[1];
  auto src_row = [&](int r) { return flip ? rows - 1 - r : r; };
  std::vector<double> el(rows);
  for (int r = 0; r < rows; ++r) el[r] = image.beam_elevation_deg[src_row(r)] * kDeg;
  img.row_el_lo.resize(rows), img.row_el_hi.resize(rows);
  for (int r = 0; r < rows; ++r) {
    const double below = r > 0 ? 0.5 * (el[r - 1] + el[r]) : el[r] - (rows > 1 ? 0.5 * (el[1] - el[0]) : 0.5 * std::abs(step_deg) * kDeg);
    const double above = r + 1 < rows ? 0.5 * (el[r] + el[r + 1])
                                      : el[r] + (rows > 1 ? 0.5 * (el[r] - el[r - 1]) : 0.5 * std::abs(step_deg) * kDeg);
    img.row_el_lo[r] = static_cast<float>(std::max(below, -0.5 * M_PI));
    img.row_el_hi[r] = static_cast<float>(std::min(above, 0.5 * M_PI));
  }
  img.BuildLut();
  img.az_step = static_cast<float>(step_deg * kDeg);
  img.inv_az_step = 1.0f / img.az_step;
  img.full_circle = std::abs(std::abs(step_deg) * cols - 360.0) < 1e-6 * 360.0;
  img.period_cols = static_cast<float>(360.0 / std::abs(step_deg));
  img.row_az0.assign(rows, static_cast<float>(std::remainder(image.azimuth_start_deg, 360.0) * kDeg));

  const bool color = config.integrate_color;
  const size_t bins = static_cast<size_t>(rows) * cols;
  img.range.assign(bins, 0.0f);
  if (color) img.rgb.assign(bins, Eigen::Vector3f::Zero());
  size_t valid = 0;
  float far = 0.0f;
  const float lo = static_cast<float>(config.min_range_m), hi = static_cast<float>(config.max_range_m);
  for (int r = 0; r < rows; ++r) {
    const size_t src = static_cast<size_t>(src_row(r)) * cols, dst = static_cast<size_t>(r) * cols;
    for (int c = 0; c < cols; ++c) {
      const float d = image.range_m[src + c];
      if (!(d >= lo && d <= hi)) continue;
      img.range[dst + c] = d, ++valid, far = std::max(far, d);
      if (color) img.rgb[dst + c] = image.colors[src + c];
    }
  }
  img.max_range = far;
  IntegrationStats stats;
  stats.points = valid;
  if (valid == 0) return stats;
  fusion_detail::RequireReachInRange("IntegrateRangeImage", volume, T_world_sensor,
                                     far + volume.truncation_m() + 2.0 * fusion_detail::kLeafDim * volume.voxel_size_m());
  const IntegrationStats fused = fusion_detail::FuseSpherical(volume, img, T_world_sensor, fusion_detail::FuseParamsOf(config));
  stats.voxel_updates = fused.voxel_updates;
  stats.leaves_touched = fused.leaves_touched;
  return stats;
}

}  // namespace voxfuse
