#include <voxfuse/outliers/detector.hpp>

#include <voxfuse/core/error.hpp>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <istream>
#include <ostream>
#include <sstream>

namespace voxfuse::outliers {
namespace {

constexpr const char* kMagic = "voxfuse-outlier-model";
constexpr int kVersion = 1;

Eigen::VectorXd RawScore(const Detector& det, const Eigen::MatrixXd& z, int num_threads) {
  if (const auto* g = std::get_if<Gmm>(&det.model))
    return -GmmLogDensity(*g, z, num_threads).array() - det.score_offset;
  if (const auto* m = std::get_if<MahalanobisModel>(&det.model)) return MahalanobisScore(*m, z);
  return KMeansScore(std::get<KMeansModel>(det.model), z, num_threads);
}

bool PositiveDefinite(const Eigen::MatrixXd& m) {
  return m.isApprox(m.transpose()) && Eigen::LLT<Eigen::MatrixXd>(m).info() == Eigen::Success;
}

// --- text format -------------------------------------------------------------------------------------------------

void PutVector(std::ostream& out, const char* key, const Eigen::VectorXd& v) {
  out << key << ' ' << v.size();
  for (long i = 0; i < v.size(); ++i) out << ' ' << v[i];
  out << '\n';
}

void PutMatrix(std::ostream& out, const char* key, const Eigen::MatrixXd& m) {
  out << key << ' ' << m.rows() << ' ' << m.cols();
  for (long r = 0; r < m.rows(); ++r)
    for (long c = 0; c < m.cols(); ++c) out << ' ' << m(r, c);
  out << '\n';
}

class Reader {
 public:
  Reader(std::istream& in, std::string source) : in_(in), source_(std::move(source)) {}
  [[noreturn]] void Fail(const std::string& what) const {
    throw Error(source_ + ": line " + std::to_string(line_) + ": " + what);
  }
  // Next line as a stream positioned after its key, which must be `key`.
  std::istringstream& Line(const std::string& key) {
    std::string text;
    do {
      if (!std::getline(in_, text)) {
        ++line_;
        Fail("unexpected end of model file, expected '" + key + "'");
      }
      ++line_;
      if (!text.empty() && text.back() == '\r') text.pop_back();
    } while (text.empty());
    current_.clear();
    current_.str(text);
    std::string found;
    current_ >> found;
    if (found != key) Fail("expected '" + key + "', found '" + found + "'");
    return current_;
  }
  template <typename T>
  T Value(const std::string& key) {
    T v{};
    if (!(Line(key) >> v)) Fail("'" + key + "' needs a value");
    End();
    return v;
  }
  void End() {
    std::string extra;
    if (current_ >> extra) Fail("unexpected '" + extra + "' at the end of the line");
  }
  long Count(std::istringstream& s, const std::string& what, long max = 1 << 20) {
    long n = -1;
    if (!(s >> n) || n < 0 || n > max) Fail("bad size of " + what);
    return n;
  }
  double Number(std::istringstream& s, const std::string& what) {
    std::string token;
    if (!(s >> token)) Fail("too few numbers in " + what);
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end != token.c_str() + token.size() || !std::isfinite(v)) Fail("bad number '" + token + "' in " + what);
    return v;
  }
  Eigen::VectorXd Vector(const std::string& key, long expected) {
    auto& s = Line(key);
    const long n = Count(s, key);
    if (expected >= 0 && n != expected)
      Fail("'" + key + "' has " + std::to_string(n) + " values, expected " + std::to_string(expected));
    Eigen::VectorXd v(n);
    for (long i = 0; i < n; ++i) v[i] = Number(s, key);
    End();
    return v;
  }
  Eigen::MatrixXd Matrix(const std::string& key, long rows, long cols) {
    auto& s = Line(key);
    const long r = Count(s, key), c = Count(s, key);
    if ((rows >= 0 && r != rows) || (cols >= 0 && c != cols))
      Fail("'" + key + "' is " + std::to_string(r) + " x " + std::to_string(c) + ", expected " + std::to_string(rows) +
           " x " + std::to_string(cols));
    Eigen::MatrixXd m(r, c);
    for (long i = 0; i < r; ++i)
      for (long j = 0; j < c; ++j) m(i, j) = Number(s, key);
    End();
    return m;
  }

 private:
  std::istream& in_;
  std::string source_;
  std::istringstream current_;
  long line_ = 1;  // the header line is read before the Reader starts
};

}  // namespace

std::string MethodName(Method method) {
  switch (method) {
    case Method::kGmm:
      return "gmm";
    case Method::kMahalanobis:
      return "mahalanobis";
    case Method::kKMeans:
      return "kmeans";
  }
  return "unknown";
}

Method ParseMethod(const std::string& name) {
  for (Method m : {Method::kGmm, Method::kMahalanobis, Method::kKMeans})
    if (MethodName(m) == name) return m;
  throw Error("unknown outlier method '" + name + "' (gmm, mahalanobis or kmeans)");
}

double Quantile(Eigen::VectorXd values, double q) {
  Require(values.size() >= 1, "quantile of no values");
  Require(q >= 0 && q <= 1, "quantile must be in [0, 1]");
  std::sort(values.data(), values.data() + values.size());
  const double pos = q * static_cast<double>(values.size() - 1);
  const long lo = static_cast<long>(std::floor(pos));
  const long hi = std::min<long>(lo + 1, values.size() - 1);
  return values[lo] + (pos - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

Detector FitDetector(const Eigen::MatrixXd& samples, const DetectorConfig& config) {
  Require(config.threshold_quantile > 0 && config.threshold_quantile <= 1,
          "DetectorConfig::threshold_quantile must be in (0, 1]");
  Require(config.threshold_margin >= 1, "DetectorConfig::threshold_margin must be >= 1");
  Require(samples.rows() > config.features.window, "outlier detector: " + std::to_string(samples.rows()) +
                                                       " training samples, need more than one window of " +
                                                       std::to_string(config.features.window));
  Detector det;
  det.method = config.method;
  det.features = config.features;
  det.channels = static_cast<int>(samples.cols());
  det.threshold_quantile = config.threshold_quantile;
  det.threshold_margin = config.threshold_margin;
  const Eigen::MatrixXd features = WindowFeatures(samples, config.features);
  det.standardiser = FitStandardiser(features, config.min_scale);
  const Eigen::MatrixXd z = Standardise(det.standardiser, features);
  switch (config.method) {
    case Method::kGmm:
      det.model = FitGmm(z, config.gmm);
      break;
    case Method::kMahalanobis:
      det.model = FitMahalanobis(z, config.mahalanobis);
      break;
    case Method::kKMeans:
      det.model = FitKMeans(z, config.kmeans);
      break;
  }
  Eigen::VectorXd scores =
      RawScore(det, z, config.method == Method::kGmm ? config.gmm.num_threads : config.kmeans.num_threads);
  if (config.method == Method::kGmm) {
    det.score_offset = scores.minCoeff();
    scores.array() -= det.score_offset;
  }
  det.threshold = config.threshold_margin * Quantile(scores, config.threshold_quantile);
  return det;
}

Eigen::VectorXd ScoreFeatures(const Detector& detector, const Eigen::MatrixXd& standardised_features, int num_threads) {
  return RawScore(detector, standardised_features, num_threads);
}

Eigen::VectorXd ScoreSamples(const Detector& detector, const Eigen::MatrixXd& samples, int num_threads) {
  Require(samples.cols() == detector.channels, "outlier detector: fitted on " + std::to_string(detector.channels) +
                                                   " channels, given " + std::to_string(samples.cols()));
  return RawScore(detector, Standardise(detector.standardiser, WindowFeatures(samples, detector.features)),
                  num_threads);
}

void WriteDetector(std::ostream& out, const Detector& det) {
  const auto flags = out.flags();
  const auto precision = out.precision();
  out << std::setprecision(17);
  const WindowFeatureConfig& f = det.features;
  out << kMagic << ' ' << kVersion << '\n'
      << "method " << MethodName(det.method) << '\n'
      << "channels " << det.channels << '\n'
      << "window " << f.window << '\n'
      << "feature_groups " << f.mean << ' ' << f.log_variance << ' ' << f.log_diff_energy << ' ' << f.log_max_diff
      << ' ' << f.repeats << '\n'
      << "variance_floor " << f.variance_floor << '\n'
      << "threshold_quantile " << det.threshold_quantile << '\n'
      << "threshold_margin " << det.threshold_margin << '\n'
      << "threshold " << det.threshold << '\n'
      << "score_offset " << det.score_offset << '\n';
  PutVector(out, "standardiser_mean", det.standardiser.mean);
  PutVector(out, "standardiser_scale", det.standardiser.scale);
  if (const auto* g = std::get_if<Gmm>(&det.model)) {
    out << "components " << g->weights.size() << ' ' << g->diagonal << '\n';
    PutVector(out, "weights", g->weights);
    for (size_t k = 0; k < g->means.size(); ++k) {
      PutVector(out, "mean", g->means[k]);
      PutMatrix(out, "covariance", g->covariances[k]);
    }
  } else if (const auto* m = std::get_if<MahalanobisModel>(&det.model)) {
    out << "shrinkage " << m->shrinkage << '\n';
    PutVector(out, "mean", m->mean);
    PutMatrix(out, "covariance", m->covariance);
  } else {
    PutMatrix(out, "centres", std::get<KMeansModel>(det.model).centres);
  }
  out << "end\n";
  out.flags(flags);
  out.precision(precision);
}

Detector ReadDetector(std::istream& in, const std::string& source) {
  Reader r(in, source);
  {
    std::string first;
    if (!std::getline(in, first) || first.rfind(kMagic, 0) != 0)
      throw Error(source + ": not a voxfuse outlier model file (no '" + kMagic + "' header)");
    std::istringstream s(first.substr(std::string(kMagic).size()));
    int version = 0;
    if (!(s >> version) || version != kVersion)
      throw Error(source + ": unsupported outlier model version (this build reads version " + std::to_string(kVersion) +
                  ")");
  }
  Detector det;
  const std::string method = r.Value<std::string>("method");
  try {
    det.method = ParseMethod(method);
  } catch (const Error&) {
    r.Fail("unknown method '" + method + "'");
  }
  det.channels = r.Value<int>("channels");
  if (det.channels < 1 || det.channels > 4096) r.Fail("bad channel count");
  WindowFeatureConfig& f = det.features;
  f.window = r.Value<int>("window");
  {
    auto& s = r.Line("feature_groups");
    if (!(s >> f.mean >> f.log_variance >> f.log_diff_energy >> f.log_max_diff >> f.repeats))
      r.Fail("feature_groups needs 5 flags (0/1)");
    r.End();
  }
  f.variance_floor = r.Value<double>("variance_floor");
  long dim = 0;
  try {
    dim = FeatureCount(f, det.channels);
  } catch (const Error& e) {
    r.Fail(std::string("invalid feature settings: ") + e.what());
  }
  det.threshold_quantile = r.Value<double>("threshold_quantile");
  det.threshold_margin = r.Value<double>("threshold_margin");
  det.threshold = r.Value<double>("threshold");
  det.score_offset = r.Value<double>("score_offset");
  det.standardiser.mean = r.Vector("standardiser_mean", dim);
  det.standardiser.scale = r.Vector("standardiser_scale", dim);
  if ((det.standardiser.scale.array() <= 0).any()) r.Fail("standardiser_scale must be positive");
  switch (det.method) {
    case Method::kGmm: {
      Gmm g;
      auto& s = r.Line("components");
      long k = r.Count(s, "components", 10000);
      if (k < 1 || !(s >> g.diagonal)) r.Fail("'components' needs a count >= 1 and a diagonal flag");
      r.End();
      g.weights = r.Vector("weights", k);
      if ((g.weights.array() <= 0).any()) r.Fail("GMM weights must be positive");
      for (long c = 0; c < k; ++c) {
        g.means.push_back(r.Vector("mean", dim));
        g.covariances.push_back(r.Matrix("covariance", dim, dim));
        if (!PositiveDefinite(g.covariances.back())) r.Fail("covariance is not positive definite");
      }
      det.model = std::move(g);
      break;
    }
    case Method::kMahalanobis: {
      MahalanobisModel m;
      m.shrinkage = r.Value<double>("shrinkage");
      m.mean = r.Vector("mean", dim);
      m.covariance = r.Matrix("covariance", dim, dim);
      if (!PositiveDefinite(m.covariance)) r.Fail("covariance is not positive definite");
      det.model = std::move(m);
      break;
    }
    case Method::kKMeans: {
      KMeansModel m;
      m.centres = r.Matrix("centres", -1, dim);
      if (m.centres.rows() < 1) r.Fail("no k-means centres");
      det.model = std::move(m);
      break;
    }
  }
  r.Line("end");
  r.End();
  return det;
}

}  // namespace voxfuse::outliers
