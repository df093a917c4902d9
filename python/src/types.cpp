// voxfuse.PointCloud and voxfuse.PinholeCamera: the value types the other bindings take and return.
#include "bindings.hpp"
#include "common.hpp"

#include <pybind11/stl.h>

namespace voxfuse::python {

void BindTypes(py::module_& m) {
  py::class_<PinholeCamera>(m, "PinholeCamera",
                            "Ideal pinhole camera in the optical frame (x right, y down, z forward); pixel centres at "
                            "integer coordinates.")
      .def(py::init([](int width, int height, double fx, double fy, double cx, double cy) {
             Require(width > 0 && height > 0, "PinholeCamera: width and height must be positive");
             Require(fx > 0 && fy > 0, "PinholeCamera: fx and fy must be positive");
             return PinholeCamera{width, height, fx, fy, cx, cy};
           }),
           py::arg("width"), py::arg("height"), py::arg("fx"), py::arg("fy"), py::arg("cx"), py::arg("cy"))
      .def_static(
          "from_K", [](const py::handle& K, int width, int height) { return CameraFromK(K, width, height); },
          py::arg("K"), py::arg("width"), py::arg("height"),
          "Camera of a 3x3 intrinsic matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew).")
      .def_readwrite("width", &PinholeCamera::width)
      .def_readwrite("height", &PinholeCamera::height)
      .def_readwrite("fx", &PinholeCamera::fx, "focal length [px]")
      .def_readwrite("fy", &PinholeCamera::fy, "focal length [px]")
      .def_readwrite("cx", &PinholeCamera::cx, "principal point [px]")
      .def_readwrite("cy", &PinholeCamera::cy, "principal point [px]")
      .def_property_readonly(
          "K",
          [](const PinholeCamera& c) {
            py::array_t<double> K({3, 3});
            auto w = K.mutable_unchecked<2>();
            for (int r = 0; r < 3; ++r)
              for (int col = 0; col < 3; ++col) w(r, col) = 0.0;
            w(0, 0) = c.fx;
            w(1, 1) = c.fy;
            w(0, 2) = c.cx;
            w(1, 2) = c.cy;
            w(2, 2) = 1.0;
            return K;
          },
          "3x3 intrinsic matrix (a new array)")
      .def("__repr__", [](const PinholeCamera& c) {
        return "PinholeCamera(width=" + std::to_string(c.width) + ", height=" + std::to_string(c.height) +
               ", fx=" + std::to_string(c.fx) + ", fy=" + std::to_string(c.fy) + ", cx=" + std::to_string(c.cx) +
               ", cy=" + std::to_string(c.cy) + ")";
      });

  py::class_<PointCloud>(m, "PointCloud",
                         "An unorganised point cloud held in C++. `points`, `normals` and `colors` are NumPy views of "
                         "the C++ storage (no copy; writes go through); they stay valid while the cloud lives and is "
                         "not reassigned. Passing a PointCloud to a function copies nothing.")
      .def(py::init([](const py::handle& points, const py::handle& normals, const py::handle& colors,
                       const py::handle& T_cloud_sensor) {
             PointCloud cloud;
             cloud.points = PointsFromArray(points, "points");
             if (!normals.is_none()) {
               cloud.normals = PointsFromArray(normals, "normals");
               if (cloud.normals.size() != cloud.points.size())
                 throw py::value_error("normals must have one row per point");
             }
             if (!colors.is_none()) cloud.colors = ColorsFromArray(colors, "colors", cloud.points.size());
             if (!T_cloud_sensor.is_none()) cloud.T_cloud_sensor = PoseFromObject(T_cloud_sensor, "T_cloud_sensor");
             return cloud;
           }),
           py::arg("points"), py::arg("normals") = py::none(), py::arg("colors") = py::none(),
           py::arg("T_cloud_sensor") = py::none(),
           "points: (N, 3) float64/float32 (copied once into C++); normals: (N, 3) or None; colors: (N, 3) RGB in "
           "[0, 1] or None; T_cloud_sensor: 4x4 sensor pose in the cloud's frame (orients normals, crops ego "
           "returns) or None.")
      .def_property(
          "points", [](py::object self) { return ViewArray(self.cast<PointCloud&>().points, self); },
          [](PointCloud& c, const py::handle& a) {
            auto p = PointsFromArray(a, "points");
            if (!c.normals.empty() && c.normals.size() != p.size()) c.normals.clear();
            if (!c.colors.empty() && c.colors.size() != p.size()) c.colors.clear();
            c.points = std::move(p);
          },
          "(N, 3) float64 view of the points [m]; assigning replaces them (and drops normals/colours of another "
          "length)")
      .def_property(
          "normals", [](py::object self) { return ViewArray(self.cast<PointCloud&>().normals, self); },
          [](PointCloud& c, const py::handle& a) {
            if (a.is_none()) {
              c.normals.clear();
              return;
            }
            auto n = PointsFromArray(a, "normals");
            if (n.size() != c.points.size()) throw py::value_error("normals must have one row per point");
            c.normals = std::move(n);
          },
          "(N, 3) float64 view of the normals, (0, 3) when there are none")
      .def_property(
          "colors", [](py::object self) { return ViewArray(self.cast<PointCloud&>().colors, self); },
          [](PointCloud& c, const py::handle& a) {
            if (a.is_none()) {
              c.colors.clear();
              return;
            }
            c.colors = ColorsFromArray(a, "colors", c.points.size());
          },
          "(N, 3) float32 view of the colours (RGB in [0, 1]), (0, 3) when there are none")
      .def_property(
          "T_cloud_sensor",
          [](const PointCloud& c) -> py::object {
            if (!c.T_cloud_sensor) return py::none();
            return PoseToArray(*c.T_cloud_sensor);
          },
          [](PointCloud& c, const py::handle& T) {
            if (T.is_none())
              c.T_cloud_sensor.reset();
            else
              c.T_cloud_sensor = PoseFromObject(T, "T_cloud_sensor");
          },
          "4x4 sensor pose in the cloud's frame (PCD VIEWPOINT), or None")
      .def("__len__", &PointCloud::size)
      .def(
          "transformed",
          [](const PointCloud& c, const py::handle& T) { return Transformed(c, PoseFromObject(T, "T")); }, py::arg("T"),
          "A new cloud with every point (and normal) mapped by the 4x4 transform T.")
      .def(
          "copy", [](const PointCloud& c) { return c; }, "A deep copy.")
      .def("__repr__", [](const PointCloud& c) {
        return "PointCloud(" + std::to_string(c.size()) + " points" + (c.HasNormals() ? ", normals" : "") +
               (c.colors.empty() ? "" : ", colors") + ")";
      });
}

PinholeCamera CameraFromK(const py::handle& K_obj, int width, int height) {
  if (py::isinstance<PinholeCamera>(K_obj)) {
    PinholeCamera c = K_obj.cast<PinholeCamera>();
    if (width > 0) c.width = width;
    if (height > 0) c.height = height;
    return c;
  }
  const auto K = py::array_t<double, py::array::forcecast>::ensure(K_obj);
  if (!K || K.ndim() != 2 || K.shape(0) != 3 || K.shape(1) != 3)
    throw py::value_error("K must be a 3x3 intrinsic matrix or a voxfuse.PinholeCamera");
  auto r = K.unchecked<2>();
  if (r(0, 1) != 0 || r(1, 0) != 0 || r(2, 0) != 0 || r(2, 1) != 0 || r(2, 2) != 1)
    throw py::value_error("K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew)");
  if (!(r(0, 0) > 0) || !(r(1, 1) > 0)) throw py::value_error("K: fx and fy must be positive");
  return PinholeCamera{width, height, r(0, 0), r(1, 1), r(0, 2), r(1, 2)};
}

}  // namespace voxfuse::python
