// TSDF integration of depth images and lidar scans into a voxfuse.Volume.
#include "bindings.hpp"
#include "common.hpp"

#include <voxfuse/fusion/integrate.hpp>

#include <pybind11/stl.h>

namespace voxfuse::python {
namespace {

Weighting ParseWeighting(const std::string& name) {
  if (name == "constant") return Weighting::kConstant;
  if (name == "linear_dropoff") return Weighting::kLinearDropoff;
  throw py::value_error("weighting must be 'constant' or 'linear_dropoff', got '" + name + "'");
}

/// box: None (unbounded) or [min xyz, max xyz] world metres; an infinite bound leaves that side open.
void SetBox(DepthIntegrationConfig& c, const py::handle& box) {
  if (box.is_none()) return;
  const auto a = py::array_t<double, py::array::forcecast>::ensure(box);
  if (!a || a.ndim() != 2 || a.shape(0) != 2 || a.shape(1) != 3)
    throw py::value_error("box must be [[min x, min y, min z], [max x, max y, max z]] (shape (2, 3))" +
                          (a ? ", got shape " + ShapeText(a) : std::string()));
  const auto r = a.unchecked<2>();
  c.box_min_m = Eigen::Vector3d(r(0, 0), r(0, 1), r(0, 2));
  c.box_max_m = Eigen::Vector3d(r(1, 0), r(1, 1), r(1, 2));
}

IntegrationStats Depth(Volume& volume, const py::handle& depth_obj, const py::handle& K, const py::handle& T,
                       double depth_scale, double min_depth, double max_depth, const std::string& weighting,
                       float max_weight, bool space_carving, const py::handle& color_obj, int num_threads,
                       const py::handle& box) {
  const DepthImage depth = DepthFromArray(depth_obj, depth_scale, "depth");
  const PinholeCamera camera = CameraFromK(K, depth.width, depth.height);
  const Pose T_world_camera = PoseFromObject(T, "T_world_camera");
  DepthIntegrationConfig c;
  c.min_depth_m = min_depth;
  c.max_depth_m = max_depth;
  c.weighting = ParseWeighting(weighting);
  c.max_weight = max_weight;
  c.space_carving = space_carving;
  c.num_threads = num_threads;
  SetBox(c, box);
  RgbImage color;
  if (!color_obj.is_none()) color = RgbFromArray(color_obj, "color");
  py::gil_scoped_release release;
  return IntegrateDepth(volume, depth, camera, T_world_camera, c, color_obj.is_none() ? nullptr : &color);
}

IntegrationStats Scan(Volume& volume, const py::handle& points, const py::handle& T, double min_range, double max_range,
                      const std::string& weighting, float max_weight, bool space_carving, const py::handle& colors,
                      int num_threads) {
  PointCloud storage;
  const PointCloud& given = CloudFromObject(points, storage, "points");
  PointCloud with_colors;
  const PointCloud* cloud = &given;
  if (!colors.is_none()) {
    // Colours given separately: the points move from a converted array, or are copied from a PointCloud.
    with_colors.points = &given == &storage ? std::move(storage.points) : given.points;
    with_colors.colors = ColorsFromArray(colors, "colors", with_colors.points.size());
    cloud = &with_colors;
  }
  const Pose T_world_sensor = PoseFromObject(T, "T_world_sensor");
  ScanIntegrationConfig c;
  c.min_range_m = min_range;
  c.max_range_m = max_range;
  c.weighting = ParseWeighting(weighting);
  c.max_weight = max_weight;
  c.space_carving = space_carving;
  c.num_threads = num_threads;
  c.integrate_color = !cloud->colors.empty();
  py::gil_scoped_release release;
  return IntegrateScan(volume, *cloud, T_world_sensor, c);
}

}  // namespace

void BindFusion(py::module_& m) {
  py::class_<IntegrationStats>(m, "IntegrationStats", "What one integration call did.")
      .def_readonly("points", &IntegrationStats::points, "valid measurements used (pixels or scan points)")
      .def_readonly("voxel_updates", &IntegrationStats::voxel_updates, "voxel running-average updates")
      .def_readonly("leaves_touched", &IntegrationStats::leaves_touched, "8^3 leaves updated")
      .def("__repr__", [](const IntegrationStats& s) {
        return "IntegrationStats(points=" + std::to_string(s.points) +
               ", voxel_updates=" + std::to_string(s.voxel_updates) +
               ", leaves_touched=" + std::to_string(s.leaves_touched) + ")";
      });

  m.def("integrate_depth", &Depth, py::arg("volume"), py::arg("depth"), py::arg("K"), py::arg("T_world_camera"),
        py::arg("depth_scale") = 1000.0, py::arg("min_depth") = 0.1, py::arg("max_depth") = 5.0,
        py::arg("weighting") = "constant", py::arg("max_weight") = 256.0f, py::arg("space_carving") = false,
        py::arg("color") = py::none(), py::arg("num_threads") = 0, py::arg("box") = py::none(),
        "Fuses one depth image seen from T_world_camera (4x4). depth: (H, W) uint16 in units of 1/depth_scale m "
        "(1000 = millimetres, as 7-Scenes PNGs; converted exactly as the PNG reader does) or float32 metres "
        "(depth_scale ignored); 0 / NaN = invalid. K: 3x3 intrinsics or a PinholeCamera. color: optional (H, W, 3) "
        "uint8. box: optional [[min x, y, z], [max x, y, z]] world metres (+-inf = open side): only the 8^3 leaves "
        "whose voxel centres' bounding box meets it are created or updated, with exactly the values an unbounded "
        "call gives them (default None = unbounded). The GIL is released while fusing. Returns IntegrationStats.");
  m.def("integrate_scan", &Scan, py::arg("volume"), py::arg("points"), py::arg("T_world_sensor"),
        py::arg("min_range") = 0.5, py::arg("max_range") = 100.0, py::arg("weighting") = "constant",
        py::arg("max_weight") = 256.0f, py::arg("space_carving") = false, py::arg("colors") = py::none(),
        py::arg("num_threads") = 0,
        "Fuses one lidar scan: points (N, 3) in the sensor frame (array or PointCloud; a PointCloud's colours are "
        "fused when present, or give colors (N, 3) in [0, 1]) taken from T_world_sensor (4x4). Returns "
        "IntegrationStats.");
}

}  // namespace voxfuse::python
