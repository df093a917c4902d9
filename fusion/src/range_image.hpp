// Internal: the spherical range image both lidar integrators fuse through (sensor frame, x forward, z up).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <vector>

namespace voxfuse::fusion_detail {

/// atan2 within 1e-5 rad (Abramowitz & Stegun 4.4.47 on [0, 1], folded to all octants); 0 at the origin.
inline float FastAtan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float mx = std::max(ax, ay), mn = std::min(ax, ay);
  const float a = mx > 0.0f ? mn / mx : 0.0f;
  const float s = a * a;
  float r = a * (0.9998660f + s * (-0.3302995f + s * (0.1801410f + s * (-0.0851330f + s * 0.0208351f))));
  if (ay > ax) r = 1.57079632679f - r;
  if (x < 0.0f) r = 3.14159265359f - r;
  return y < 0.0f ? -r : r;
}

/// Rows are elevation bins (beams), columns azimuth bins; each bin holds the nearest return's range (0 = none).
/// A direction maps to its row through a fine lookup table over elevation, then to the nearest column of that
/// row (each row has its own azimuth phase, as the rings of a spinning lidar do).
struct SphericalImage {
  int rows = 0, cols = 0;
  std::vector<float> range;        ///< rows * cols, row-major; 0 = empty bin
  std::vector<Eigen::Vector3f> rgb;  ///< per bin when colour is fused, else empty

  // Elevation -> row: lut[(el - lut_el0) * lut_inv_step] (rounded down), -1 = no beam there.
  std::vector<std::int16_t> lut;
  float lut_el0 = 0.0f, lut_inv_step = 0.0f;
  std::vector<float> row_el_lo, row_el_hi;  ///< elevation bounds of each row [rad]

  // Azimuth -> column: c = round((az - row_az0[row]) * inv_az_step); wrapped modulo cols when full_circle.
  std::vector<float> row_az0;  ///< azimuth of column 0's centre per row [rad]
  float az_step = 0.0f, inv_az_step = 0.0f;  ///< column width [rad] (negative = clockwise columns)
  bool full_circle = true;
  float period_cols = 0.0f;  ///< columns per revolution, 2 pi / |az_step| (used when !full_circle)
  float max_range = 0.0f;  ///< largest range of any bin [m]
  /// Smallest / largest range of the returns within 1 row and 2 columns of each bin (+inf / -inf when none;
  /// 2 columns because neighbouring rows have their own phase, shifting their columns by up to one):
  /// filled by ComputeNeighbourBounds().
  std::vector<float> nb_min, nb_max;

  void ComputeNeighbourBounds(int num_threads);

  /// Where a sensor-frame voxel centre at range r (> 0) falls: its row and column, or (beyond the outer rows
  /// or a sector's columns) the edge bin when within `reach` [rad] of it; row = -1 when neither.
  struct Projection {
    int row = -1, col = -1;
    float el = 0.0f, az = 0.0f, pos = 0.0f, col_rad = 0.0f;
    float outside = 0.0f;  ///< angle beyond the edge bin [rad], 0 when inside
  };
  Projection Project(float x, float y, float z, float r, float reach) const {
    Projection p;
    const float rho = std::sqrt(x * x + y * y);
    p.el = FastAtan2(z, rho);
    const float fe = (p.el - lut_el0) * lut_inv_step;
    int row = fe >= 0.0f && fe < static_cast<float>(lut.size()) ? lut[static_cast<size_t>(fe)] : -1;
    if (row < 0) {
      if (p.el < row_el_lo.front() && row_el_lo.front() - p.el <= reach) {
        row = 0, p.outside = row_el_lo.front() - p.el;
      } else if (p.el >= row_el_hi.back() && p.el - row_el_hi.back() <= reach) {
        row = rows - 1, p.outside = p.el - row_el_hi.back();
      } else {
        return p;
      }
    }
    p.az = FastAtan2(y, x);
    p.col_rad = std::abs(az_step) * rho / r;
    int col = Column(p.az, row, &p.pos);
    if (col < 0) {  // beyond a sector's columns: the nearer edge column, if close enough
      const bool left = p.pos < 0.0f;
      const float beyond = (left ? -0.5f - p.pos : p.pos - (static_cast<float>(cols) - 0.5f)) * p.col_rad;
      if (beyond > reach) return p;
      col = left ? 0 : cols - 1;
      p.outside = std::max(p.outside, beyond);
    }
    p.row = row, p.col = col;
    return p;
  }

  /// Among the bins near p's (one row and two columns either side) whose area lies within `reach` [rad] of the
  /// voxel's direction and whose return puts the voxel (range r) within +-trunc: the nearest (ties: lowest
  /// bin), or -1. These are the beams that cross the voxel's cell.
  long long NearestInBand(const Projection& p, float reach, float r, float trunc) const {
    long long best = -1;
    float best_d2 = reach * reach;
    // The window: one row and two columns either side (neighbouring rows' phases shift their columns by up
    // to one). Its precomputed range bounds rule most voxels out at once.
    const size_t own = static_cast<size_t>(p.row) * cols + p.col;
    if (!(r >= nb_min[own] - trunc && r <= nb_max[own] + trunc)) return -1;
    const int r0 = std::max(0, p.row - 1), r1 = std::min(rows - 1, p.row + 1);
    const int span = 2;
    for (int rr = r0; rr <= r1; ++rr) {
      const float lo = row_el_lo[static_cast<size_t>(rr)], hi = row_el_hi[static_cast<size_t>(rr)];
      const float de = p.el < lo ? lo - p.el : (p.el > hi ? p.el - hi : 0.0f);
      if (de * de > best_d2) continue;
      float pos = 0.0f;
      ColumnPosition(p.az, rr, &pos);
      const int c0 = static_cast<int>(std::floor(pos + 0.5f));
      for (int dc = -span; dc <= span; ++dc) {
        int cc = c0 + dc;
        const float dcol = std::max(0.0f, std::abs(pos - static_cast<float>(cc)) - 0.5f) * p.col_rad;
        const float d2 = de * de + dcol * dcol;
        if (d2 > best_d2) continue;
        if (full_circle) {
          cc = Wrap(cc);
        } else if (cc < 0 || cc >= cols) {
          continue;
        }
        const long long b = static_cast<long long>(rr) * cols + cc;
        const float m = range[static_cast<size_t>(b)];
        if (!(m > 0.0f && std::abs(m - r) <= trunc)) continue;
        if (best < 0 || d2 < best_d2 || b < best) best = b, best_d2 = d2;
      }
    }
    return best;
  }

  /// Position of azimuth `az` in `row` in columns (column c covers [c - 0.5, c + 0.5)): unwrapped so that a
  /// sector's columns are 0 .. cols - 1 and directions before column 0 are negative.
  float ColumnPosition(float az, int row, float* pos) const {
    float fc = (az - row_az0[static_cast<size_t>(row)]) * inv_az_step + 0.5f;
    if (full_circle) {
      *pos = fc - 0.5f;
      return fc;
    }
    fc -= period_cols * std::floor(fc / period_cols);
    if (fc >= static_cast<float>(cols) && fc - static_cast<float>(cols) > 0.5f * (period_cols - static_cast<float>(cols)))
      fc -= period_cols;
    *pos = fc - 0.5f;
    return fc;
  }

  /// Column index modulo cols, without a division for indices within one revolution of [0, cols).
  int Wrap(int c) const {
    if (c < 0) c += cols;
    if (c >= cols) c -= cols;
    if (c < 0 || c >= cols) c = (c % cols + cols) % cols;
    return c;
  }

  /// Column of azimuth `az` [rad] in `row`, or -1 beyond a sector's columns; `pos` = position in columns
  /// (column c covers [c - 0.5, c + 0.5)), unwrapped to the sector's revolution.
  int Column(float az, int row, float* pos) const {
    float fc = (az - row_az0[static_cast<size_t>(row)]) * inv_az_step + 0.5f;
    if (full_circle) {
      *pos = fc - 0.5f;
      return Wrap(static_cast<int>(std::floor(fc)));
    }
    fc -= period_cols * std::floor(fc / period_cols);  // the revolution starting half a column before column 0
    // Beyond the last column: closer to column 0 going backwards? Report a signed position for the edge test.
    *pos = fc - 0.5f;
    if (fc >= static_cast<float>(cols)) {
      if (fc - static_cast<float>(cols) > 0.5f * (period_cols - static_cast<float>(cols))) *pos = fc - 0.5f - period_cols;
      return -1;
    }
    return static_cast<int>(fc);
  }

  /// Bin covering a sensor-frame direction (need not be unit), or -1 when no bin covers it.
  long long Bin(float x, float y, float z) const {
    const float el = FastAtan2(z, std::sqrt(x * x + y * y));
    const float fe = (el - lut_el0) * lut_inv_step;
    if (!(fe >= 0.0f && fe < static_cast<float>(lut.size()))) return -1;
    const int row = lut[static_cast<size_t>(fe)];
    if (row < 0) return -1;
    float pos = 0.0f;
    const int col = Column(FastAtan2(y, x), row, &pos);
    return col < 0 ? -1 : static_cast<long long>(row) * cols + col;
  }

  /// Centre direction (unit) of a bin and the largest angle [rad] from it to any direction the bin covers.
  Eigen::Vector3d BinCentre(int row, int col, double* half_angle) const;

  /// Fills the elevation lookup table from row_el_lo / row_el_hi (rows sorted by elevation, disjoint).
  void BuildLut();
};

/// Bins an unorganised scan (points in the sensor frame): rows from `beam_elevations_rad` when given, else
/// from the rings of the scan's elevation histogram, else uniform; columns of `az_step_rad` when positive,
/// else estimated from the typical azimuth gap between neighbours of one ring. Keeps the nearest return per
/// bin (ties: the lower point index). `valid[i]` marks the points to use. Deterministic.
SphericalImage BinScan(const std::vector<Eigen::Vector3d>& points_sensor, const std::vector<std::uint8_t>& valid,
                       const std::vector<double>& beam_elevations_rad, double az_step_rad,
                       const std::vector<Eigen::Vector3f>* colors, int num_threads);

}  // namespace voxfuse::fusion_detail
