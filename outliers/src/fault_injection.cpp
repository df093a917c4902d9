#include <voxfuse/outliers/fault_injection.hpp>

#include <voxfuse/core/error.hpp>

#include "random.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace voxfuse::outliers {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d RandomUnit(detail::Random& random) {
  Eigen::Vector3d v(random.Normal(), random.Normal(), random.Normal());
  while (v.norm() < 1e-6) v = Eigen::Vector3d(random.Normal(), random.Normal(), random.Normal());
  return v.normalized();
}

Eigen::Vector3d RandomPerpendicular(const Eigen::Vector3d& axis, detail::Random& random) {
  Eigen::Vector3d v = RandomUnit(random);
  v -= v.dot(axis) * axis;
  while (v.norm() < 1e-6) {
    v = RandomUnit(random);
    v -= v.dot(axis) * axis;
  }
  return v.normalized();
}

// Direction of gravity in the sensor frame: the mean specific force over the samples just before `begin`.
Eigen::Vector3d GravityBefore(const Eigen::MatrixXd& s, long begin, long span) {
  const long from = std::max(0L, begin - span);
  Eigen::Vector3d g = s.block(from, 3, begin - from, 3).colwise().mean().transpose();
  return g.norm() > 1e-6 ? g.normalized() : Eigen::Vector3d::UnitZ();
}

long Duration(FaultKind kind, const FaultConfig& c, detail::Random& random) {
  switch (kind) {
    case FaultKind::kImpact:
      return random.Integer(c.impact_min, c.impact_max);
    case FaultKind::kTilt:
      return random.Integer(c.tilt_min, c.tilt_max);
    case FaultKind::kSkid:
      return random.Integer(c.skid_min, c.skid_max);
    case FaultKind::kFrozen:
      return random.Integer(c.frozen_min, c.frozen_max);
    case FaultKind::kGyroNoise:
      return random.Integer(c.gyro_noise_min, c.gyro_noise_max);
    case FaultKind::kSpike:
      return 1;
  }
  return 1;
}

void Apply(Eigen::MatrixXd& s, const Fault& f, const FaultConfig& c, detail::Random& random) {
  const long b = f.begin, len = f.end - f.begin;
  const double rate = c.sample_rate_hz;
  switch (f.kind) {
    case FaultKind::kImpact: {
      // An impact starts at its peak force and rings down: a decaying cosine.
      const Eigen::Vector3d dir = RandomUnit(random);
      const double amplitude = random.Uniform(c.impact_amplitude_min, c.impact_amplitude_max);
      const double freq = random.Uniform(c.impact_frequency_min, c.impact_frequency_max);
      const double tau = std::max(1.0, static_cast<double>(len) / 3.0);  // decay [samples]
      for (long t = 0; t < len; ++t) {
        const double a = amplitude * std::exp(-static_cast<double>(t) / tau) *
                         std::cos(2 * kPi * freq * static_cast<double>(t) / rate);
        s.block(b + t, 3, 1, 3) += a * dir.transpose();
      }
      break;
    }
    case FaultKind::kTilt: {
      const Eigen::Vector3d gravity = GravityBefore(s, b, 50);
      const Eigen::Vector3d axis = RandomPerpendicular(gravity, random);
      const double angle = random.Uniform(c.tilt_angle_min_deg, c.tilt_angle_max_deg) * kPi / 180.0;
      const long ramp = std::max(1L, std::min(40L, len / 3));  // turn in and out over at most 0.2 s
      auto theta = [&](long t) {  // smoothstep up, hold, smoothstep down; 0 outside [0, len)
        if (t < 0 || t >= len) return 0.0;
        const double u = std::min({1.0, static_cast<double>(t + 1) / ramp, static_cast<double>(len - t) / ramp});
        return angle * u * u * (3 - 2 * u);
      };
      for (long t = 0; t < len; ++t) {
        // The body turned by theta about `axis`: a world-fixed vector appears turned by -theta in the body frame,
        // and the gyro reads the turn rate d(theta)/dt about the axis.
        const Eigen::Matrix3d r = Eigen::AngleAxisd(-theta(t), axis).toRotationMatrix();
        const Eigen::Vector3d accel = s.block(b + t, 3, 1, 3).transpose();
        s.block(b + t, 3, 1, 3) = (r * accel).transpose();
        const double rate_rad_s = (theta(t) - theta(t - 1)) * rate;
        s.block(b + t, 0, 1, 3) += rate_rad_s * axis.transpose();
      }
      break;
    }
    case FaultKind::kSkid: {
      const Eigen::Vector3d gravity = GravityBefore(s, b, 50);
      const Eigen::Vector3d lateral = RandomPerpendicular(gravity, random);
      const double yaw = random.Uniform(c.skid_rate_min, c.skid_rate_max) * (random.Uniform() < 0.5 ? -1 : 1);
      const double acc = random.Uniform(c.skid_lateral_min, c.skid_lateral_max);
      for (long t = 0; t < len; ++t) {
        const double profile = std::sin(kPi * (static_cast<double>(t) + 0.5) / static_cast<double>(len));
        s.block(b + t, 0, 1, 3) += yaw * profile * gravity.transpose();
        s.block(b + t, 3, 1, 3) += acc * profile * lateral.transpose();
      }
      break;
    }
    case FaultKind::kFrozen: {
      const long which = random.Integer(0, 2);  // 0 gyro, 1 accel, 2 both
      const long col = which == 1 ? 3 : 0;
      const long cols = which == 2 ? 6 : 3;
      const Eigen::RowVectorXd stuck = s.block(b - 1, col, 1, cols);
      for (long t = 0; t < len; ++t) s.block(b + t, col, 1, cols) = stuck;
      break;
    }
    case FaultKind::kGyroNoise: {
      const double sigma = random.Uniform(c.gyro_noise_sigma_min, c.gyro_noise_sigma_max);
      for (long t = 0; t < len; ++t)
        for (int a = 0; a < 3; ++a) s(b + t, a) += sigma * random.Normal();
      break;
    }
    case FaultKind::kSpike: {
      const long channel = random.Integer(0, 5);
      const double sign = random.Uniform() < 0.5 ? -1 : 1;
      const double mag = channel < 3 ? random.Uniform(c.spike_gyro_min, c.spike_gyro_max)
                                     : random.Uniform(c.spike_accel_min, c.spike_accel_max);
      s(b, channel) = sign * mag;
      break;
    }
  }
}

}  // namespace

std::string FaultKindName(FaultKind kind) {
  switch (kind) {
    case FaultKind::kImpact:
      return "impact";
    case FaultKind::kTilt:
      return "tilt";
    case FaultKind::kSkid:
      return "skid";
    case FaultKind::kFrozen:
      return "frozen";
    case FaultKind::kGyroNoise:
      return "gyro_noise";
    case FaultKind::kSpike:
      return "spike";
  }
  return "unknown";
}

std::vector<Fault> InjectFaults(Eigen::MatrixXd& samples, FaultKind kind, int count, long separation,
                                std::uint64_t seed, const FaultConfig& config) {
  Require(samples.cols() == 6, "fault injection: samples must have 6 columns (gyro xyz, accel xyz)");
  Require(count >= 0, "fault injection: count must be >= 0");
  Require(separation >= 1, "fault injection: separation must be >= 1");
  Require(config.sample_rate_hz > 0, "FaultConfig::sample_rate_hz must be > 0");
  detail::Random random(seed * 0x2545F4914F6CDD1Dull + static_cast<std::uint64_t>(kind) + 1);
  std::vector<long> lengths(static_cast<size_t>(count));
  long needed = separation * (count + 1);
  for (auto& l : lengths) {
    l = Duration(kind, config, random);
    Require(l >= 1, "FaultConfig: fault durations must be >= 1 sample");
    needed += l;
  }
  const long n = samples.rows();
  Require(needed <= n, "fault injection: " + std::to_string(count) + " faults with separation " +
                           std::to_string(separation) + " need " + std::to_string(needed) + " samples, stream has " +
                           std::to_string(n));
  // Spread the slack over the count + 1 gaps at random (sorted uniform cut points).
  const long slack = n - needed;
  std::vector<long> cuts(static_cast<size_t>(count));
  for (auto& c : cuts) c = random.Integer(0, slack);
  std::sort(cuts.begin(), cuts.end());
  std::vector<Fault> faults;
  long position = separation;
  long previous_cut = 0;
  for (int i = 0; i < count; ++i) {
    position += cuts[i] - previous_cut;
    previous_cut = cuts[i];
    Fault f{kind, position, position + lengths[i]};
    faults.push_back(f);
    position = f.end + separation;
  }
  for (const Fault& f : faults) Apply(samples, f, config, random);
  return faults;
}

std::vector<std::uint8_t> WindowLabels(const std::vector<Fault>& faults, long num_samples, int window) {
  Require(window >= 1 && num_samples >= window, "window labels: need at least one window");
  std::vector<long> prefix(static_cast<size_t>(num_samples) + 1, 0);  // prefix[t] = faulty samples before t
  std::vector<std::uint8_t> faulty(static_cast<size_t>(num_samples), 0);
  for (const Fault& f : faults)
    for (long t = std::max(0L, f.begin); t < std::min(num_samples, f.end); ++t) faulty[t] = 1;
  for (long t = 0; t < num_samples; ++t) prefix[t + 1] = prefix[t] + faulty[t];
  std::vector<std::uint8_t> labels(static_cast<size_t>(num_samples - window + 1));
  for (long i = 0; i < static_cast<long>(labels.size()); ++i) labels[i] = prefix[i + window] - prefix[i] > 0;
  return labels;
}

}  // namespace voxfuse::outliers
