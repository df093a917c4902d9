// IMU outlier detectors (outliers/): fit on clean samples, score windows, save / load; features; fault injection.
#include "bindings.hpp"
#include "common.hpp"

#include <voxfuse/io/atomic_file.hpp>
#include <voxfuse/outliers/detector.hpp>
#include <voxfuse/outliers/fault_injection.hpp>

#include <pybind11/stl.h>

#include <fstream>
#include <sstream>

namespace voxfuse::python {
namespace {

namespace vo = outliers;

py::array MatrixToArray(const Eigen::MatrixXd& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  auto w = a.mutable_unchecked<2>();
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) w(r, c) = m(r, c);
  return a;
}

py::array VectorToArray(const Eigen::VectorXd& v) {
  std::vector<double> out(v.data(), v.data() + v.size());
  const auto n = static_cast<py::ssize_t>(out.size());
  return OwningArray(std::move(out), {n});
}

vo::WindowFeatureConfig Features(int window) {
  vo::WindowFeatureConfig f;
  f.window = window;
  return f;
}

vo::FaultKind ParseKind(const std::string& name) {
  for (int k = 0; k < vo::kFaultKindCount; ++k)
    if (vo::FaultKindName(static_cast<vo::FaultKind>(k)) == name) return static_cast<vo::FaultKind>(k);
  throw py::value_error("fault kind must be impact, tilt, skid, frozen, gyro_noise or spike, got '" + name + "'");
}

vo::Detector Fit(const py::handle& samples_obj, const std::string& method, int window, double threshold_quantile,
                 double threshold_margin, int components, bool diagonal, int clusters, double shrinkage,
                 std::uint64_t seed, int num_threads) {
  const Eigen::MatrixXd samples = MatrixFromArray(samples_obj, "samples");
  vo::DetectorConfig c;
  c.method = vo::ParseMethod(method);
  c.features = Features(window);
  c.threshold_quantile = threshold_quantile;
  c.threshold_margin = threshold_margin;
  c.gmm.components = components;
  c.gmm.diagonal = diagonal;
  c.gmm.seed = seed;
  c.gmm.num_threads = num_threads;
  c.kmeans.clusters = clusters;
  c.kmeans.seed = seed;
  c.kmeans.num_threads = num_threads;
  c.mahalanobis.shrinkage = shrinkage;
  py::gil_scoped_release release;
  return vo::FitDetector(samples, c);
}

py::array Score(const vo::Detector& d, const py::handle& samples_obj, int num_threads) {
  const Eigen::MatrixXd samples = MatrixFromArray(samples_obj, "samples");
  Eigen::VectorXd scores;
  {
    py::gil_scoped_release release;
    scores = vo::ScoreSamples(d, samples, num_threads);
  }
  return VectorToArray(scores);
}

}  // namespace

void BindOutliers(py::module_& m) {
  py::class_<vo::Detector>(m, "OutlierDetector",
                           "A fitted IMU outlier detector: window features of (N, channels) samples (gyro xyz "
                           "[rad/s], accel xyz [m/s^2]), standardised, scored by a GMM (negative log density), "
                           "Mahalanobis distance or k-means distance; a window is an outlier when its score > "
                           "threshold.")
      .def_static("fit", &Fit, py::arg("samples"), py::arg("method") = "gmm", py::arg("window") = 200,
                  py::arg("threshold_quantile") = 0.995, py::arg("threshold_margin") = 1.0, py::arg("components") = 3,
                  py::arg("diagonal") = true, py::arg("clusters") = 8, py::arg("shrinkage") = -1.0, py::arg("seed") = 1,
                  py::arg("num_threads") = 0,
                  "Fits on clean (inlier) samples (N, channels); method 'gmm', 'mahalanobis' or 'kmeans'; the "
                  "threshold is threshold_quantile of the training scores times threshold_margin.")
      .def("score", &Score, py::arg("samples"), py::arg("num_threads") = 0,
           "Score of every complete window: (N - window + 1,) float64, row i = window ending at sample "
           "i + window - 1.")
      .def(
          "flags",
          [](const vo::Detector& d, const py::handle& samples, int num_threads) {
            return Score(d, samples, num_threads).attr("__gt__")(d.threshold);
          },
          py::arg("samples"), py::arg("num_threads") = 0, "score(samples) > threshold, as a bool array.")
      .def_property_readonly("method", [](const vo::Detector& d) { return vo::MethodName(d.method); })
      .def_property_readonly("window", [](const vo::Detector& d) { return d.features.window; })
      .def_readonly("threshold", &vo::Detector::threshold)
      .def_readonly("channels", &vo::Detector::channels)
      .def(
          "save",
          [](const vo::Detector& d, const std::string& path) {
            std::ostringstream out;
            vo::WriteDetector(out, d);
            io::WriteFileAtomically(path, out.str());
          },
          py::arg("path"), "Writes the model as text (reads back with identical scores).")
      .def_static(
          "load",
          [](const std::string& path) {
            std::ifstream in(path);
            if (!in) throw Error(path + ": cannot open the outlier model file");
            return vo::ReadDetector(in, path);
          },
          py::arg("path"), "Reads a model written by save() or `voxfuse imu-outliers`.")
      .def("__repr__", [](const vo::Detector& d) {
        return "OutlierDetector(method='" + vo::MethodName(d.method) +
               "', window=" + std::to_string(d.features.window) + ", threshold=" + std::to_string(d.threshold) + ")";
      });

  m.def(
      "window_features",
      [](const py::handle& samples, int window) {
        return MatrixToArray(vo::WindowFeatures(MatrixFromArray(samples, "samples"), Features(window)));
      },
      py::arg("samples"), py::arg("window") = 200,
      "Sliding-window features (N - window + 1, F) of (N, channels) samples (default feature set).");
  m.def(
      "feature_names", [](int channels, int window) { return vo::FeatureNames(Features(window), channels); },
      py::arg("channels") = 6, py::arg("window") = 200, "Names of the window_features columns.");
  m.def(
      "inject_faults",
      [](const py::handle& samples_obj, const std::string& kind, int count, long separation, std::uint64_t seed) {
        Eigen::MatrixXd samples = MatrixFromArray(samples_obj, "samples", 6);
        std::vector<vo::Fault> faults;
        {
          py::gil_scoped_release release;
          faults = vo::InjectFaults(samples, ParseKind(kind), count, separation, seed);
        }
        py::list list;
        for (const vo::Fault& f : faults) list.append(py::make_tuple(vo::FaultKindName(f.kind), f.begin, f.end));
        return py::make_tuple(MatrixToArray(samples), list);
      },
      py::arg("samples"), py::arg("kind"), py::arg("count"), py::arg("separation"), py::arg("seed") = 1,
      "Injects `count` synthetic faults (impact, tilt, skid, frozen, gyro_noise, spike) into a copy of (N, 6) "
      "samples: (faulty samples, [(kind, begin, end), ...]).");
  m.def(
      "window_labels",
      [](const std::vector<std::tuple<std::string, long, long>>& faults, long num_samples, int window) {
        std::vector<vo::Fault> fs;
        for (const auto& [kind, begin, end] : faults) fs.push_back({ParseKind(kind), begin, end});
        std::vector<std::uint8_t> labels = vo::WindowLabels(fs, num_samples, window);
        const auto n = static_cast<py::ssize_t>(labels.size());
        return OwningArray(std::move(labels), {n});
      },
      py::arg("faults"), py::arg("num_samples"), py::arg("window") = 200,
      "1 for every trailing window that overlaps a fault (rows match OutlierDetector.score).");
}

}  // namespace voxfuse::python
