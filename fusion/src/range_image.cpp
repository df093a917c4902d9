#include "range_image.hpp"

#include <algorithm>
#include <cmath>

namespace voxfuse::fusion_detail {

Eigen::Vector3d SphericalImage::BinCentre(int row, int col, double* half_angle) const {
  const double lo = row_el_lo[static_cast<size_t>(row)], hi = row_el_hi[static_cast<size_t>(row)];
  const double el = 0.5 * (lo + hi);
  const double az = static_cast<double>(row_az0[static_cast<size_t>(row)]) + col * static_cast<double>(az_step);
  // Any covered direction is within half the row height along the meridian plus half a column along a
  // parallel (whose arc is at most the column's angle): a bound that holds at every elevation. Padded for the
  // elevation table's cell and the float arithmetic (FastAtan2: 1e-5 rad) that map voxels to bins.
  *half_angle = 0.5 * (hi - lo) + 0.5 * std::abs(static_cast<double>(az_step)) + 1.0 / lut_inv_step + 1e-4;
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}

void SphericalImage::BuildLut() {
  lut.clear();
  if (row_el_lo.empty()) return;
  float min_height = 1e9f;
  for (size_t r = 0; r < row_el_lo.size(); ++r) min_height = std::min(min_height, row_el_hi[r] - row_el_lo[r]);
  const float span = row_el_hi.back() - row_el_lo.front();
  // Cells of at most 1/16 of the narrowest row (row bounds then move by at most that), capped in size.
  const float step = std::max(min_height / 16.0f, span / float(1 << 20));
  lut_el0 = row_el_lo.front();
  lut_inv_step = 1.0f / step;
  const size_t cells = static_cast<size_t>(std::ceil(span * lut_inv_step)) + 1;
  lut.assign(cells, -1);
  for (size_t c = 0; c < cells; ++c) {
    const float el = lut_el0 + (static_cast<float>(c) + 0.5f) * step;  // cell centre
    const auto it = std::upper_bound(row_el_lo.begin(), row_el_lo.end(), el);
    if (it == row_el_lo.begin()) continue;
    const size_t r = static_cast<size_t>(it - row_el_lo.begin()) - 1;
    if (el < row_el_hi[r]) lut[c] = static_cast<std::int16_t>(r);
  }
}

}  // namespace voxfuse::fusion_detail

namespace voxfuse::fusion_detail {

void SphericalImage::ComputeNeighbourBounds(int num_threads) {
  const size_t bins = static_cast<size_t>(rows) * cols;
  std::vector<float> row_min(bins), row_max(bins);
  // Pass 1: along columns (+-2, wrapping on a full circle); pass 2: across rows (+-1). Min / max only, so the
  // result does not depend on the thread count.
#pragma omp parallel for num_threads(num_threads) schedule(static)
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      float lo = INFINITY, hi = -INFINITY;
      for (int dc = -2; dc <= 2; ++dc) {
        int cc = c + dc;
        if (full_circle) {
          cc = (cc % cols + cols) % cols;
        } else if (cc < 0 || cc >= cols) {
          continue;
        }
        const float m = range[static_cast<size_t>(r) * cols + cc];
        if (m > 0.0f) lo = std::min(lo, m), hi = std::max(hi, m);
      }
      row_min[static_cast<size_t>(r) * cols + c] = lo, row_max[static_cast<size_t>(r) * cols + c] = hi;
    }
  }
  nb_min.assign(bins, INFINITY), nb_max.assign(bins, -INFINITY);
#pragma omp parallel for num_threads(num_threads) schedule(static)
  for (int r = 0; r < rows; ++r)
    for (int rr = std::max(0, r - 1); rr <= std::min(rows - 1, r + 1); ++rr)
      for (int c = 0; c < cols; ++c) {
        const size_t i = static_cast<size_t>(r) * cols + c, j = static_cast<size_t>(rr) * cols + c;
        nb_min[i] = std::min(nb_min[i], row_min[j]), nb_max[i] = std::max(nb_max[i], row_max[j]);
      }
}

}  // namespace voxfuse::fusion_detail
