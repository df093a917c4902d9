// Sliding-window features of a multichannel sensor stream (an IMU: gyro xyz [rad/s], accel xyz [m/s^2]).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace voxfuse::outliers {

/// Which statistics describe one window of `window` samples. Channels come in sensors of 3 consecutive axes (gyro,
/// accel). `mean` and `log_variance` add one value per channel; the difference and repeat groups one value per
/// sensor, computed on the 3-axis first difference d_t = x_t - x_{t-1} (t inside the window), so a fault along any
/// direction counts in full instead of being split over axes.
struct WindowFeatureConfig {
  int window = 200;  ///< samples per window (>= 3); 200 = 1 s at EuRoC's 200 Hz
  /// Per-channel mean (channel units): where the sensor points (gravity direction, a stuck bias).
  bool mean = true;
  /// Per-channel log(sample variance + variance_floor): motion energy (the original detector's only feature).
  bool log_variance = true;
  /// Per sensor log(mean |d_t|^2 + variance_floor): high-frequency energy (impacts, noise bursts).
  bool log_diff_energy = true;
  /// Per sensor log(max |d_t| + sqrt(variance_floor)): a single-sample spike or the onset of an impact moves this,
  /// hardly the variance of a 200-sample window.
  bool log_max_diff = true;
  /// Per sensor log(1 + number of steps with d_t = 0 exactly on all 3 axes). A frozen sensor repeats on every
  /// step; a live, noisy, quantised sensor rarely on all three axes at once.
  bool repeats = true;
  /// Added before taking logs [channel units^2]; keeps log finite on a constant channel. 1e-12 is far below the
  /// ADIS16448's quantisation step squared (~5e-7 (rad/s)^2, ~7e-5 (m/s^2)^2).
  double variance_floor = 1e-12;
};

/// Number of features per window for `channels` input channels (a multiple of 3 when a per-sensor group is on).
/// @throw voxfuse::Error on an invalid config.
int FeatureCount(const WindowFeatureConfig& config, int channels);

/// Feature names in column order, e.g. "mean_0", "log_var_3", "log_max_diff_s1" (s = sensor).
std::vector<std::string> FeatureNames(const WindowFeatureConfig& config, int channels);

/// One row per complete window: row i describes samples [i, i + window), i.e. the window that ends at sample
/// i + window - 1. Output is (N - window + 1) x FeatureCount; O(N * channels) (running sums, re-summed exactly once
/// per window length so rounding does not accumulate on long streams). samples: N x channels, finite.
/// @throw voxfuse::Error when N < window or the config is invalid.
Eigen::MatrixXd WindowFeatures(const Eigen::MatrixXd& samples, const WindowFeatureConfig& config);

}  // namespace voxfuse::outliers
