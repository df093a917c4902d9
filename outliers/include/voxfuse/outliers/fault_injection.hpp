// Synthetic IMU faults injected at known times into a real log, for evaluating detectors. Columns of the samples:
// gyro xyz [rad/s], accel xyz [m/s^2] (6 columns); 200 Hz is assumed only through the durations' defaults.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace voxfuse::outliers {

enum class FaultKind {
  kImpact,     ///< short damped high-frequency acceleration burst along a random direction
  kTilt,       ///< gravity turned by tens of degrees about an axis perpendicular to it, with the matching rate
  kSkid,       ///< yaw-rate burst about gravity with lateral acceleration
  kFrozen,     ///< gyro, accel or both stuck at the last value before the fault
  kGyroNoise,  ///< white noise added to the three gyro axes
  kSpike,      ///< one sample of one channel replaced by a large value
};
constexpr int kFaultKindCount = 6;

/// "impact", "tilt", "skid", "frozen", "gyro_noise", "spike".
std::string FaultKindName(FaultKind kind);

/// One injected fault: samples [begin, end) are altered.
struct Fault {
  FaultKind kind = FaultKind::kImpact;
  long begin = 0;
  long end = 0;
};

/// Magnitudes and durations (durations in samples, uniform in [min, max]). Defaults at 200 Hz.
struct FaultConfig {
  long impact_min = 2, impact_max = 40;  ///< 10-200 ms
  /// Peak [m/s^2]: 1.5-5 g, above the ~12 m/s^2 largest sample-to-sample change of EuRoC's in-flight vibration, so
  /// an impact is a shock and not just more of the rotor vibration.
  double impact_amplitude_min = 15, impact_amplitude_max = 50;
  double impact_frequency_min = 30, impact_frequency_max = 80;  ///< [Hz], below the 100 Hz Nyquist limit
  long tilt_min = 60, tilt_max = 400;                           ///< 0.3-2 s including a 50 ms turn in and out
  double tilt_angle_min_deg = 20, tilt_angle_max_deg = 60;
  long skid_min = 20, skid_max = 200;                 ///< 0.1-1 s, half-sine profile
  double skid_rate_min = 1.0, skid_rate_max = 3.0;    ///< peak yaw rate [rad/s]
  double skid_lateral_min = 3, skid_lateral_max = 8;  ///< peak lateral acceleration [m/s^2]
  /// A stuck value for one sample is a valid reading, so frozen faults last at least 0.1 s.
  long frozen_min = 20, frozen_max = 400;
  long gyro_noise_min = 20, gyro_noise_max = 400;                 ///< 0.1-2 s
  double gyro_noise_sigma_min = 0.1, gyro_noise_sigma_max = 0.5;  ///< per axis [rad/s]
  double spike_gyro_min = 2, spike_gyro_max = 8;                  ///< |spike| on a gyro channel [rad/s]
  double spike_accel_min = 15, spike_accel_max = 60;              ///< |spike| on an accel channel [m/s^2]
  double sample_rate_hz = 200;
};

/// Injects `count` faults of `kind` into a copy of `samples` (N x 6) at random, non-overlapping places at least
/// `separation` samples apart (and from the ends), so each fault is one event for a trailing window of that
/// length. Returns the faults sorted by begin. Deterministic for a seed.
/// @throw voxfuse::Error when the faults cannot be placed (stream too short for count and separation).
std::vector<Fault> InjectFaults(Eigen::MatrixXd& samples, FaultKind kind, int count, long separation,
                                std::uint64_t seed, const FaultConfig& config = {});

/// label[t] = 1 when the trailing window [t - window + 1, t] overlaps a fault, for t in [window - 1, N): index
/// t - window + 1, matching the rows of WindowFeatures.
std::vector<std::uint8_t> WindowLabels(const std::vector<Fault>& faults, long num_samples, int window);

}  // namespace voxfuse::outliers
