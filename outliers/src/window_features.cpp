#include <voxfuse/outliers/window_features.hpp>

#include <voxfuse/core/error.hpp>

#include <cmath>
#include <deque>

namespace voxfuse::outliers {
namespace {

bool PerSensor(const WindowFeatureConfig& c) { return c.log_diff_energy || c.log_max_diff || c.repeats; }

void Validate(const WindowFeatureConfig& config, int channels) {
  Require(config.window >= 3, "WindowFeatureConfig::window must be >= 3, got " + std::to_string(config.window));
  Require(config.variance_floor > 0, "WindowFeatureConfig::variance_floor must be > 0");
  Require(channels >= 1, "window features need at least one channel");
  Require(!PerSensor(config) || channels % 3 == 0,
          "WindowFeatureConfig: per-sensor features need channels in groups of 3, got " + std::to_string(channels));
  Require(config.mean || config.log_variance || PerSensor(config), "WindowFeatureConfig: no feature enabled");
}

// Running mean and sample variance over a window of n values, re-summed exactly every n steps; values are shifted
// by the first value of each re-sum so the squares do not cancel catastrophically.
class RunningMoments {
 public:
  explicit RunningMoments(long n) : n_(n) {}
  template <typename Get>
  void Resum(Get get, long begin) {
    shift_ = get(begin);
    sum_ = sum_sq_ = 0;
    for (long t = begin; t < begin + n_; ++t) Add(get(t));
  }
  void Add(double v) {
    const double d = v - shift_;
    sum_ += d;
    sum_sq_ += d * d;
  }
  void Remove(double v) {
    const double d = v - shift_;
    sum_ -= d;
    sum_sq_ -= d * d;
  }
  double Mean() const { return shift_ + sum_ / static_cast<double>(n_); }
  double Variance() const {
    const double v = (sum_sq_ - sum_ * sum_ / static_cast<double>(n_)) / static_cast<double>(n_ - 1);
    return v > 0 ? v : 0;
  }

 private:
  long n_;
  double shift_ = 0, sum_ = 0, sum_sq_ = 0;
};

// Sliding maximum of v(t) over t in [begin, begin + length) as begin advances by one (monotonic deque).
class SlidingMax {
 public:
  template <typename Get>
  double Advance(Get v, long begin, long length) {
    const long first_new = queue_.empty() && next_ == 0 ? begin : next_;
    for (long t = first_new; t < begin + length; ++t) {
      while (!queue_.empty() && v(queue_.back()) <= v(t)) queue_.pop_back();
      queue_.push_back(t);
    }
    next_ = begin + length;
    while (queue_.front() < begin) queue_.pop_front();
    return v(queue_.front());
  }

 private:
  std::deque<long> queue_;
  long next_ = 0;
};

}  // namespace

int FeatureCount(const WindowFeatureConfig& config, int channels) {
  Validate(config, channels);
  return (int(config.mean) + int(config.log_variance)) * channels +
         (int(config.log_diff_energy) + int(config.log_max_diff) + int(config.repeats)) * (channels / 3);
}

std::vector<std::string> FeatureNames(const WindowFeatureConfig& config, int channels) {
  Validate(config, channels);
  std::vector<std::string> names;
  auto group = [&](bool on, const char* prefix, int count) {
    if (on)
      for (int c = 0; c < count; ++c) names.push_back(prefix + std::to_string(c));
  };
  group(config.mean, "mean_", channels);
  group(config.log_variance, "log_var_", channels);
  group(config.log_diff_energy, "log_diff_energy_s", channels / 3);
  group(config.log_max_diff, "log_max_diff_s", channels / 3);
  group(config.repeats, "repeats_s", channels / 3);
  return names;
}

Eigen::MatrixXd WindowFeatures(const Eigen::MatrixXd& samples, const WindowFeatureConfig& config) {
  const int channels = static_cast<int>(samples.cols());
  const int count = FeatureCount(config, channels);
  const long n = samples.rows();
  const long w = config.window;
  Require(n >= w, "window features: " + std::to_string(n) + " samples, fewer than one window of " + std::to_string(w));
  const long rows = n - w + 1;
  Eigen::MatrixXd out(rows, count);
  const double floor = config.variance_floor;
  int column = 0;

  // Window i covers samples [i, i + w) and the differences d_t for t in [i + 1, i + w).
  if (config.mean || config.log_variance) {
    const int mean_col = column;
    const int var_col = column + (config.mean ? channels : 0);
    for (int c = 0; c < channels; ++c) {
      const auto x = [&](long t) { return samples(t, c); };
      RunningMoments moments(w);
      for (long i = 0; i < rows; ++i) {
        if (i % w == 0) {
          moments.Resum(x, i);
        } else {
          moments.Remove(x(i - 1));
          moments.Add(x(i + w - 1));
        }
        if (config.mean) out(i, mean_col + c) = moments.Mean();
        if (config.log_variance) out(i, var_col + c) = std::log(moments.Variance() + floor);
      }
    }
    column += (int(config.mean) + int(config.log_variance)) * channels;
  }
  const int sensors = channels / 3;
  const int energy_col = column;
  const int max_col = energy_col + (config.log_diff_energy ? sensors : 0);
  const int repeat_col = max_col + (config.log_max_diff ? sensors : 0);
  if (!PerSensor(config)) return out;
  for (int s = 0; s < sensors; ++s) {
    // Per-step quantities for t >= 1 (index 0 unused).
    std::vector<double> norm2(static_cast<size_t>(n), 0.0), norm(static_cast<size_t>(n), 0.0);
    std::vector<int> repeat(static_cast<size_t>(n), 0);
    for (long t = 1; t < n; ++t) {
      const Eigen::Vector3d d = (samples.block(t, 3 * s, 1, 3) - samples.block(t - 1, 3 * s, 1, 3)).transpose();
      norm2[t] = d.squaredNorm();
      norm[t] = std::sqrt(norm2[t]);
      repeat[t] = d.isZero(0.0) ? 1 : 0;
    }
    double energy = 0;
    long repeats = 0;
    SlidingMax max_norm;
    for (long i = 0; i < rows; ++i) {
      if (i % w == 0) {  // exact re-sum once per window length
        energy = 0;
        repeats = 0;
        for (long t = i + 1; t < i + w; ++t) {
          energy += norm2[t];
          repeats += repeat[t];
        }
      } else {
        energy += norm2[i + w - 1] - norm2[i];
        repeats += repeat[i + w - 1] - repeat[i];
      }
      if (config.log_diff_energy)
        out(i, energy_col + s) = std::log(std::max(energy, 0.0) / static_cast<double>(w - 1) + floor);
      if (config.log_max_diff)
        out(i, max_col + s) =
            std::log(max_norm.Advance([&](long t) { return norm[t]; }, i + 1, w - 1) + std::sqrt(floor));
      if (config.repeats) out(i, repeat_col + s) = std::log1p(static_cast<double>(repeats));
    }
  }
  return out;
}

}  // namespace voxfuse::outliers
