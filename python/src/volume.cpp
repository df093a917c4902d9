// voxfuse.Volume and what reads it: mesh extraction, raycasting, voxel access, .vdb files.
#include "bindings.hpp"
#include "common.hpp"

#include <voxfuse/core/mesh.hpp>
#include <voxfuse/core/raycast.hpp>
#include <voxfuse/core/volume.hpp>
#include <voxfuse/io/vdb_io.hpp>

#include <pybind11/stl.h>

#include <cmath>
#include <limits>

namespace voxfuse::python {
namespace {

Volume MakeVolume(double voxel_size, const std::optional<double>& truncation, const std::string& units) {
  VolumeConfig c;
  c.voxel_size_m = voxel_size;
  c.truncation_m = truncation.value_or(3.0 * voxel_size);
  c.units = units;
  return Volume(c);
}

/// Every active voxel in tree order (leaf by leaf): coordinates, SDF, weight.
py::tuple Voxels(const Volume& volume) {
  std::vector<Eigen::Vector3i> ijk;
  std::vector<float> sdf, weight;
  {
    py::gil_scoped_release release;
    const size_t n = volume.ActiveVoxelCount();
    ijk.reserve(n);
    sdf.reserve(n);
    weight.reserve(n);
    const VoxelCodec& codec = volume.codec();
    for (auto leaf = volume.grid().tree().cbeginLeaf(); leaf; ++leaf)
      for (auto it = leaf->cbeginValueOn(); it; ++it) {
        const openvdb::Coord c = it.getCoord();
        ijk.emplace_back(c.x(), c.y(), c.z());
        sdf.push_back(codec.Sdf(*it));
        weight.push_back(VoxelCodec::Weight(*it));
      }
  }
  const auto n = static_cast<py::ssize_t>(sdf.size());
  return py::make_tuple(OwningArray(std::move(ijk)), OwningArray(std::move(sdf), {n}),
                        OwningArray(std::move(weight), {n}));
}

py::tuple Sample(const Volume& volume, const py::handle& points_obj, float min_weight) {
  const std::vector<Eigen::Vector3d> points = PointsFromArray(points_obj, "points");
  const size_t n = points.size();
  std::vector<float> sdf(n), weight(n);
  std::vector<Eigen::Vector3f> gradient(n);
  {
    py::gil_scoped_release release;
    SdfSampler sampler(volume);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (size_t i = 0; i < n; ++i) {
      const auto s = sampler.Sample(points[i], min_weight);
      sdf[i] = s ? s->sdf_m : nan;
      weight[i] = s ? s->weight : 0.0f;
      gradient[i] = s ? s->gradient : Eigen::Vector3f::Constant(nan);
    }
  }
  const auto rows = static_cast<py::ssize_t>(n);
  return py::make_tuple(OwningArray(std::move(sdf), {rows}), OwningArray(std::move(gradient)),
                        OwningArray(std::move(weight), {rows}));
}

py::tuple Mesh(const Volume& volume, float min_weight, float max_jump_truncations, bool normals, int num_threads) {
  MeshConfig c;
  c.min_weight = min_weight;
  c.max_jump_truncations = max_jump_truncations;
  c.num_threads = num_threads;
  TriangleMesh mesh;
  {
    py::gil_scoped_release release;
    mesh = ExtractMesh(volume, c);
  }
  if (normals)
    return py::make_tuple(OwningArray(std::move(mesh.vertices)), OwningArray(std::move(mesh.triangles)),
                          OwningArray(std::move(mesh.vertex_normals)));
  return py::make_tuple(OwningArray(std::move(mesh.vertices)), OwningArray(std::move(mesh.triangles)));
}

py::tuple RaycastBinding(const Volume& volume, const py::handle& K, const py::handle& T, int width, int height,
                         double min_depth, double max_depth, float min_weight, double step_fraction, int num_threads) {
  const PinholeCamera camera = CameraFromK(K, width, height);
  if (camera.width <= 0 || camera.height <= 0)
    throw py::value_error("raycast: give width and height (or a PinholeCamera with its size)");
  const Pose T_world_camera = PoseFromObject(T, "T_world_camera");
  RaycastConfig c;
  c.min_depth_m = min_depth;
  c.max_depth_m = max_depth;
  c.min_weight = min_weight;
  c.step_fraction = step_fraction;
  c.num_threads = num_threads;
  RaycastImage image;
  {
    py::gil_scoped_release release;
    image = Raycast(volume, camera, T_world_camera, c);
  }
  const py::ssize_t h = camera.height, w = camera.width;
  py::array normals = OwningArray(std::move(image.normals_camera));
  return py::make_tuple(DepthToArray(std::move(image.depth)), normals.attr("reshape")(h, w, 3));
}

py::array Shade(const py::handle& depth_obj, const py::handle& normals_obj) {
  RaycastImage image;
  image.depth = DepthFromArray(depth_obj, 1.0, "depth");
  const py::array n = py::array::ensure(normals_obj);
  if (!n || n.ndim() != 3 || n.shape(0) != image.depth.height || n.shape(1) != image.depth.width || n.shape(2) != 3)
    throw py::value_error("normals must have shape (H, W, 3) matching depth");
  const std::vector<Eigen::Vector3d> normals = PointsFromArray(n.attr("reshape")(-1, 3), "normals");
  image.normals_camera.resize(normals.size());
  for (size_t i = 0; i < normals.size(); ++i) image.normals_camera[i] = normals[i].cast<float>();
  RgbImage rgb = ShadeNormals(image);
  const py::ssize_t h = rgb.height, w = rgb.width;
  return OwningArray(std::move(rgb.data), {h, w, 3});
}

}  // namespace

void BindVolume(py::module_& m) {
  py::class_<Volume>(m, "Volume",
                     "A sparse truncated signed distance volume on one OpenVDB grid. Voxel (i, j, k) is centred at "
                     "(i, j, k) * voxel_size; the SDF is positive in front of surfaces (free space), clamped to "
                     "+-truncation; a voxel is active once observed.")
      .def(py::init(&MakeVolume), py::arg("voxel_size") = 0.02, py::arg("truncation") = py::none(),
           py::arg("units") = "m",
           "voxel_size: voxel edge [m]; truncation: SDF clamp [m] (default 3 voxels); units: unit of world "
           "coordinates, stored in the file.")
      .def_property_readonly("voxel_size", &Volume::voxel_size_m, "voxel edge [m]")
      .def_property_readonly("truncation", &Volume::truncation_m, "truncation distance [m]")
      .def_property_readonly("units", [](const Volume& v) { return v.config().units; })
      .def_property_readonly("active_voxel_count", &Volume::ActiveVoxelCount, "observed voxels")
      .def_property_readonly("leaf_count", &Volume::LeafCount, "8^3 leaves holding observed voxels")
      .def_property_readonly("memory_bytes", &Volume::MemoryBytes, "bytes held by the grids")
      .def_property_readonly("has_color", [](const Volume& v) { return v.color() != nullptr; })
      .def_property_readonly("empty", &Volume::empty)
      .def_property_readonly(
          "bounding_box",
          [](const Volume& v) {
            const Eigen::AlignedBox3d b = v.BoundingBoxWorld();
            return py::make_tuple(OwningArray(std::vector<double>{b.min().x(), b.min().y(), b.min().z()}, {3}),
                                  OwningArray(std::vector<double>{b.max().x(), b.max().y(), b.max().z()}, {3}));
          },
          "(min, max) world corners around the active voxels [m]; min > max when empty")
      .def(
          "get_voxel",
          [](const Volume& v, int i, int j, int k) -> py::object {
            const auto value = v.GetVoxel(openvdb::Coord(i, j, k));
            if (!value) return py::none();
            return py::make_tuple(value->sdf_m, value->weight);
          },
          py::arg("i"), py::arg("j"), py::arg("k"), "(sdf [m], weight) of voxel (i, j, k), or None when unobserved")
      .def(
          "set_voxel",
          [](Volume& v, int i, int j, int k, float sdf, float weight) {
            v.SetVoxel(openvdb::Coord(i, j, k), sdf, weight);
          },
          py::arg("i"), py::arg("j"), py::arg("k"), py::arg("sdf"), py::arg("weight"),
          "Sets (activates) one voxel; sdf is clamped to +-truncation.")
      .def("voxels", &Voxels,
           "Every active voxel in tree order: (ijk (N, 3) int32, sdf (N,) float32 [m], weight (N,) float32).")
      .def("sample", &Sample, py::arg("points"), py::arg("min_weight") = 0.0f,
           "Trilinear SDF at world points (N, 3): (sdf (N,) float32 [m], gradient (N, 3) float32, weight (N,) "
           "float32); NaN where a point is out of the observed band (any of its 8 voxels unobserved or below "
           "min_weight).")
      .def("prune_below_weight", &Volume::PruneBelowWeight, py::arg("min_weight"),
           "Forgets voxels observed with weight below min_weight.")
      .def(
          "world_to_index",
          [](const Volume& v, const py::handle& p) {
            const Eigen::Vector3d q = v.WorldToIndex(Vector3FromObject(p, "p_world"));
            return OwningArray(std::vector<double>{q.x(), q.y(), q.z()}, {3});
          },
          py::arg("p_world"), "Continuous index coordinates of a world point (voxel centres are integers).")
      .def(
          "save",
          [](const Volume& v, const std::string& path) {
            py::gil_scoped_release release;
            io::SaveVolume(v, path);
          },
          py::arg("path"), "Writes the map as an OpenVDB .vdb file (atomically; bit-exact).")
      .def_static(
          "load",
          [](const std::string& path) {
            py::gil_scoped_release release;
            return io::LoadVolume(path);
          },
          py::arg("path"), "Reads a .vdb map written by save().")
      .def("__repr__", [](const Volume& v) {
        return "Volume(voxel_size=" + std::to_string(v.voxel_size_m()) +
               ", truncation=" + std::to_string(v.truncation_m()) +
               ", active_voxels=" + std::to_string(v.ActiveVoxelCount()) + ")";
      });

  m.def(
      "save",
      [](const Volume& v, const std::string& path) {
        py::gil_scoped_release release;
        io::SaveVolume(v, path);
      },
      py::arg("volume"), py::arg("path"), "Writes a Volume as an OpenVDB .vdb file (atomically; bit-exact).");
  m.def(
      "load",
      [](const std::string& path) {
        py::gil_scoped_release release;
        return io::LoadVolume(path);
      },
      py::arg("path"), "Reads a Volume from a .vdb file written by save(). Raises voxfuse.Error naming the file.");
  m.def(
      "volume_info",
      [](const std::string& path) {
        const io::VolumeInfo info = io::ReadVolumeInfo(path);
        py::dict d;
        d["voxel_size"] = info.config.voxel_size_m;
        d["truncation"] = info.config.truncation_m;
        d["units"] = info.config.units;
        d["voxfuse_version"] = info.voxfuse_version;
        d["created_utc"] = info.created_utc;
        d["has_color"] = info.has_color;
        d["active_voxel_count"] = info.active_voxel_count;
        return d;
      },
      py::arg("path"), "Metadata of a .vdb map without reading its voxels (a dict).");

  m.def("extract_mesh", &Mesh, py::arg("volume"), py::arg("min_weight") = 0.0f, py::arg("max_jump_truncations") = 1.5f,
        py::arg("normals") = false, py::arg("num_threads") = 0,
        "Zero level set by marching cubes: (vertices (V, 3) float64 [m], triangles (T, 3) int32), plus vertex "
        "normals (V, 3) float64 when normals=True. Triangles face free space. No copy: the arrays own the C++ "
        "buffers.");
  m.def("raycast", &RaycastBinding, py::arg("volume"), py::arg("K"), py::arg("T_world_camera"), py::arg("width") = 0,
        py::arg("height") = 0, py::arg("min_depth") = 0.1, py::arg("max_depth") = 10.0, py::arg("min_weight") = 0.0f,
        py::arg("step_fraction") = 0.8, py::arg("num_threads") = 0,
        "Renders the volume from a pinhole camera (3x3 K with width/height, or a PinholeCamera): (depth (H, W) "
        "float32 z-depth [m], 0 = no hit; normals (H, W, 3) float32 in the camera frame).");
  m.def("shade_normals", &Shade, py::arg("depth"), py::arg("normals"),
        "Headlight shading of raycast normals: (H, W, 3) uint8 RGB preview, black where depth is 0.");
  m.def(
      "look_at",
      [](const py::handle& eye, const py::handle& target, const py::handle& up) {
        return PoseToArray(
            LookAt(Vector3FromObject(eye, "eye"), Vector3FromObject(target, "target"), Vector3FromObject(up, "up")));
      },
      py::arg("eye"), py::arg("target"), py::arg("up") = py::make_tuple(0.0, 0.0, 1.0),
      "4x4 T_world_camera at eye looking at target, image up as close to `up` as possible.");
}

}  // namespace voxfuse::python
