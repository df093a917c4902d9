// Part detection in a map or a cloud, and part models from meshes and clouds.
#include "bindings.hpp"
#include "common.hpp"

#include <voxfuse/recognition/detect.hpp>
#include <voxfuse/recognition/part_model.hpp>

#include <pybind11/stl.h>

namespace voxfuse::python {
namespace {

namespace vr = recognition;

std::vector<vr::Instance> Detect(const py::handle& scene_obj, const py::handle& model_obj,
                                 const std::optional<double>& resolution, const std::string& keypoints,
                                 const std::optional<double>& shot_radius, const py::handle& roi, bool refine,
                                 int num_threads) {
  vr::KeypointMethod method;
  try {
    method = vr::ParseKeypointMethod(keypoints);
  } catch (const Error&) {
    throw py::value_error("keypoints must be 'uniform', 'iss', 'harris' or 'sift', got '" + keypoints + "'");
  }
  vr::DetectionScene scene;
  double r = 0.005;  // `voxfuse detect`'s resolution for a cloud scene
  if (py::isinstance<Volume>(scene_obj)) {
    const Volume& volume = scene_obj.cast<const Volume&>();
    scene = vr::DetectionScene::FromVolume(volume);
    r = volume.voxel_size_m();
  } else {
    PointCloud storage;
    scene = vr::DetectionScene::FromCloud(CloudFromObject(scene_obj, storage, "scene"));
  }
  if (resolution) r = *resolution;
  vr::DetectConfig config = vr::DetectConfigForResolution(r, method);
  if (shot_radius) config.shot.support_radius_m = *shot_radius;
  if (!roi.is_none()) {
    const auto a = py::array_t<double, py::array::forcecast>::ensure(roi);
    if (!a || a.size() != 6) throw py::value_error("roi must be (xmin, ymin, zmin, xmax, ymax, zmax)");
    vr::AxisAlignedBox box;
    box.min_m = {a.data()[0], a.data()[1], a.data()[2]};
    box.max_m = {a.data()[3], a.data()[4], a.data()[5]};
    if ((box.min_m.array() > box.max_m.array()).any()) throw py::value_error("roi: a minimum exceeds its maximum");
    config.roi = box;
  }
  config.refine = refine;
  config.num_threads = num_threads;
  PointCloud model_storage;
  const PointCloud& model_given = CloudFromObject(model_obj, model_storage, "model");
  py::gil_scoped_release release;
  // As `voxfuse detect`: a cloud model keeps its finite points; normals by PCA when it has none.
  const PointCloud model = vr::ModelFromCloud(model_given, config.normals);
  return vr::DetectPart(scene, model, config).instances;
}

}  // namespace

void BindRecognition(py::module_& m) {
  py::class_<vr::Instance>(m, "Instance", "One detected instance of a part.")
      .def_property_readonly(
          "T_scene_model", [](const vr::Instance& i) { return PoseToArray(i.T_scene_model); },
          "4x4 pose mapping model points into the scene frame")
      .def_readonly("score", &vr::Instance::score, "mean |SDF| (map) or mean truncated NN distance (cloud) [m]")
      .def_readonly("surface_fraction", &vr::Instance::surface_fraction, "model points near the scene surface")
      .def_readonly("free_space_fraction", &vr::Instance::free_space_fraction,
                    "map scenes: model points in observed free space")
      .def_readonly("inliers", &vr::Instance::inliers, "RANSAC inliers")
      .def_readonly("group_size", &vr::Instance::group_size, "correspondences in the consistency group")
      .def_readonly("verified", &vr::Instance::verified, "passes the verification thresholds")
      .def("__repr__", [](const vr::Instance& i) {
        return std::string("Instance(verified=") + (i.verified ? "True" : "False") +
               ", score=" + std::to_string(i.score) + ", surface_fraction=" + std::to_string(i.surface_fraction) + ")";
      });

  m.def("detect_part", &Detect, py::arg("scene"), py::arg("model"), py::arg("resolution") = py::none(),
        py::arg("keypoints") = "uniform", py::arg("shot_radius") = py::none(), py::arg("roi") = py::none(),
        py::arg("refine") = true, py::arg("num_threads") = 0,
        "Finds a known part in a scene: a Volume (refined on its SDF) or a cloud (PointCloud / (N, 3) array, "
        "refined by ICP). model: PointCloud (normals by PCA when missing) or (N, 3) array; for a mesh use "
        "sample_mesh_surface first. Settings scale with `resolution` [m] (default: the map's voxel size, or 5 mm "
        "for a cloud), as `voxfuse detect`. Returns a list of Instance, verified first, best first.");
  m.def(
      "sample_mesh_surface",
      [](const py::handle& vertices, const py::handle& triangles, double spacing, size_t max_points,
         std::uint32_t seed) {
        TriangleMesh mesh;
        mesh.vertices = PointsFromArray(vertices, "vertices");
        const auto t = py::array_t<int, py::array::forcecast>::ensure(triangles);
        if (!t || t.ndim() != 2 || t.shape(1) != 3) throw py::value_error("triangles must have shape (T, 3)");
        for (py::ssize_t i = 0; i < t.shape(0); ++i) mesh.triangles.emplace_back(t.at(i, 0), t.at(i, 1), t.at(i, 2));
        vr::MeshSamplingConfig c;
        c.spacing_m = spacing;
        c.max_points = max_points;
        c.seed = seed;
        py::gil_scoped_release release;
        return vr::SampleMeshSurface(mesh, c);
      },
      py::arg("vertices"), py::arg("triangles"), py::arg("spacing") = 0.003, py::arg("max_points") = 500000,
      py::arg("seed") = 0,
      "Uniform area-weighted samples on a mesh, with outward normals (counter-clockwise winding): a PointCloud "
      "model for detect_part.");
}

}  // namespace voxfuse::python
