// File readers and writers: depth logs, depth / colour PNGs, point clouds (PCD, PLY, KITTI, LAS / LAZ), meshes,
// trajectories, IMU logs. Missing or malformed files raise voxfuse.Error naming the file.
#include "bindings.hpp"
#include "common.hpp"

#include <voxfuse/io/depth_log.hpp>
#include <voxfuse/io/image_io.hpp>
#include <voxfuse/io/imu_csv.hpp>
#include <voxfuse/io/kitti.hpp>
#include <voxfuse/io/las.hpp>
#include <voxfuse/io/mesh_io.hpp>
#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>

namespace voxfuse::python {
namespace {

namespace fs = std::filesystem;

py::array PosesToArray(const std::vector<Pose>& poses) {
  std::vector<double> flat;
  flat.reserve(poses.size() * 16);
  for (const Pose& p : poses)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) flat.push_back(p.matrix()(r, c));
  return OwningArray(std::move(flat), {static_cast<py::ssize_t>(poses.size()), 4, 4});
}

py::tuple TrajectoryTuple(const io::Trajectory& t) {
  std::vector<double> stamps = t.timestamps;
  const auto n = static_cast<py::ssize_t>(stamps.size());
  return py::make_tuple(OwningArray(std::move(stamps), {n}), PosesToArray(t.poses));
}

io::Trajectory TrajectoryFrom(const py::handle& timestamps, const py::handle& poses) {
  io::Trajectory t;
  t.poses = PosesFromArray(poses, "poses");
  if (timestamps.is_none()) {
    for (size_t i = 0; i < t.poses.size(); ++i) t.timestamps.push_back(static_cast<double>(i));
  } else {
    t.timestamps = py::cast<std::vector<double>>(timestamps);
  }
  if (t.timestamps.size() != t.poses.size()) throw py::value_error("timestamps and poses differ in length");
  return t;
}

py::dict LasHeaderDict(const io::LasHeaderInfo& h) {
  py::dict d;
  d["version"] = py::make_tuple(h.version_major, h.version_minor);
  d["point_format"] = h.point_format;
  d["record_length"] = h.record_length;
  d["point_count"] = h.point_count;
  d["scale"] = py::make_tuple(h.scale.x(), h.scale.y(), h.scale.z());
  d["offset"] = py::make_tuple(h.offset.x(), h.offset.y(), h.offset.z());
  d["bounds_min"] = py::make_tuple(h.bounds.min().x(), h.bounds.min().y(), h.bounds.min().z());
  d["bounds_max"] = py::make_tuple(h.bounds.max().x(), h.bounds.max().y(), h.bounds.max().z());
  d["system_identifier"] = h.system_identifier;
  d["generating_software"] = h.generating_software;
  d["has_geotiff_keys"] = h.has_geotiff_keys;
  d["has_wkt"] = h.has_wkt;
  d["epsg"] = h.epsg;
  const auto unit = [](const std::optional<io::LasUnit>& u) -> py::object {
    if (!u) return py::none();
    return py::make_tuple(u->name, u->metres_per_unit);
  };
  d["horizontal_unit"] = unit(h.horizontal_unit);
  d["vertical_unit"] = unit(h.vertical_unit);
  return d;
}

template <typename T>
py::array View1(std::vector<T>& v, const py::handle& base) {
  return py::array(py::dtype::of<T>(), {static_cast<py::ssize_t>(v.size())}, v.empty() ? nullptr : v.data(), base);
}

}  // namespace

void BindIo(py::module_& m) {
  py::class_<io::DepthFrame>(m, "DepthFrame", "One frame of a depth log.")
      .def_readonly("depth_path", &io::DepthFrame::depth_path, "full path of the 16-bit depth PNG")
      .def_readonly("timestamp", &io::DepthFrame::timestamp, "[s]")
      .def_property_readonly(
          "T_world_camera",
          [](const io::DepthFrame& f) -> py::object {
            if (!f.T_world_camera) return py::none();
            return PoseToArray(*f.T_world_camera);
          },
          "4x4 ground-truth pose, or None");
  py::class_<io::DepthLog>(m, "DepthLog", "An RGB-D depth sequence (7-Scenes or TUM layout).")
      .def_readonly("camera", &io::DepthLog::camera, "depth camera intrinsics (PinholeCamera)")
      .def_readonly("depth_scale", &io::DepthLog::depth_scale, "PNG units per metre")
      .def_readonly("frames", &io::DepthLog::frames, "list of DepthFrame")
      .def_readonly("layout", &io::DepthLog::layout, "'7scenes' or 'tum'")
      .def("__len__", [](const io::DepthLog& l) { return l.frames.size(); })
      .def(
          "load_depth",
          [](const io::DepthLog& log, size_t index) {
            DepthImage d;
            {
              py::gil_scoped_release release;
              d = io::LoadDepthFrame(log, index);
            }
            return DepthToArray(std::move(d));
          },
          py::arg("index"), "Depth of frame `index` as (H, W) float32 metres (0 = invalid).");
  m.def("read_depth_log", &io::ReadDepthLog, py::arg("dir"),
        "Reads a depth log folder: TUM when depth.txt exists, else 7-Scenes.");
  m.def(
      "read_depth_png",
      [](const fs::path& path, double depth_scale) { return DepthToArray(io::ReadDepthPng(path, depth_scale)); },
      py::arg("path"), py::arg("depth_scale") = 1000.0,
      "A 16-bit depth PNG as (H, W) float32 metres: value / depth_scale.");
  m.def(
      "write_depth_png",
      [](const fs::path& path, const py::handle& depth, double depth_scale) {
        io::WriteDepthPng16(path, DepthFromArray(depth, depth_scale, "depth"), depth_scale);
      },
      py::arg("path"), py::arg("depth"), py::arg("depth_scale") = 1000.0,
      "Writes depth ((H, W) float32 metres, or uint16 units) as a 16-bit PNG of round(depth * depth_scale).");
  m.def(
      "write_png", [](const fs::path& path, const py::handle& rgb) { io::WritePng(path, RgbFromArray(rgb, "image")); },
      py::arg("path"), py::arg("image"), "Writes an (H, W, 3) uint8 RGB image as PNG.");
  m.def(
      "read_rgb",
      [](const fs::path& path) {
        RgbImage rgb = io::ReadRgb(path);
        const py::ssize_t h = rgb.height, w = rgb.width;
        return OwningArray(std::move(rgb.data), {h, w, 3});
      },
      py::arg("path"), "Any 8-bit image as (H, W, 3) uint8 RGB.");

  m.def(
      "read_point_cloud",
      [](const fs::path& path) {
        py::gil_scoped_release release;
        return io::ReadPointCloud(path);
      },
      py::arg("path"),
      "Reads a PointCloud by extension: .pcd, .ply, .bin (KITTI), .las / .laz (world coordinates in float64; "
      "read_las gives them relative to a local origin, with the other LAS fields).");
  m.def(
      "write_point_cloud",
      [](const fs::path& path, const py::handle& cloud_obj, bool float64) {
        PointCloud storage;
        const PointCloud& cloud = CloudFromObject(cloud_obj, storage, "cloud");
        io::CloudWriteConfig c;
        c.float64_coordinates = float64;
        const std::string ext = path.extension().string();
        if (ext == ".ply")
          io::WritePointCloudPly(path, cloud, c);
        else if (ext == ".pcd")
          io::WritePcd(path, cloud, c);
        else
          throw py::value_error(path.string() + ": write_point_cloud writes .ply or .pcd");
      },
      py::arg("path"), py::arg("cloud"), py::arg("float64") = false,
      "Writes a PointCloud (or (N, 3) array) as binary PLY or PCD by extension.");
  m.def(
      "read_mesh",
      [](const fs::path& path) {
        TriangleMesh mesh = io::ReadMesh(path);
        return py::make_tuple(OwningArray(std::move(mesh.vertices)), OwningArray(std::move(mesh.triangles)));
      },
      py::arg("path"), "Reads a .ply, .stl or .obj mesh: (vertices (V, 3) float64, triangles (T, 3) int32).");
  m.def(
      "write_mesh",
      [](const fs::path& path, const py::handle& vertices, const py::handle& triangles, const py::handle& normals) {
        TriangleMesh mesh;
        mesh.vertices = PointsFromArray(vertices, "vertices");
        const auto t = py::array_t<int, py::array::forcecast>::ensure(triangles);
        if (!t || t.ndim() != 2 || t.shape(1) != 3) throw py::value_error("triangles must have shape (T, 3)");
        for (py::ssize_t i = 0; i < t.shape(0); ++i) mesh.triangles.emplace_back(t.at(i, 0), t.at(i, 1), t.at(i, 2));
        if (!normals.is_none()) mesh.vertex_normals = PointsFromArray(normals, "normals");
        py::gil_scoped_release release;
        io::WriteMeshPly(mesh, path);
      },
      py::arg("path"), py::arg("vertices"), py::arg("triangles"), py::arg("normals") = py::none(),
      "Writes a binary PLY mesh (coordinates narrowed to float32).");

  py::class_<io::LasCloud>(m, "LasCloud",
                           "Points of a LAS / LAZ file. `points` are float64 relative to `origin` (file units); "
                           "`xyz` gives the world coordinates (float64). Array attributes are views (no copy).")
      .def_property_readonly(
          "origin",
          [](const io::LasCloud& c) {
            return OwningArray(std::vector<double>{c.origin.x(), c.origin.y(), c.origin.z()}, {3});
          },
          "local origin subtracted from every point [file units]")
      .def_property_readonly(
          "points", [](py::object self) { return ViewArray(self.cast<io::LasCloud&>().points, self); },
          "(N, 3) float64, relative to origin")
      .def_property_readonly(
          "xyz",
          [](const io::LasCloud& c) {
            py::array_t<double> a({static_cast<py::ssize_t>(c.size()), py::ssize_t{3}});
            auto w = a.mutable_unchecked<2>();
            for (size_t i = 0; i < c.size(); ++i)
              for (int k = 0; k < 3; ++k) w(i, k) = c.origin[k] + c.points[i][k];
            return a;
          },
          "(N, 3) float64 world coordinates origin + points (a new array)")
      .def_property_readonly(
          "classification", [](py::object self) { return View1(self.cast<io::LasCloud&>().classification, self); },
          "(N,) uint8 ASPRS class")
      .def_property_readonly(
          "intensity", [](py::object self) { return View1(self.cast<io::LasCloud&>().intensity, self); }, "(N,) uint16")
      .def_property_readonly(
          "gps_time", [](py::object self) { return View1(self.cast<io::LasCloud&>().gps_time, self); },
          "(N,) float64, empty when the point format has none")
      .def_property_readonly(
          "colors", [](py::object self) { return ViewArray(self.cast<io::LasCloud&>().colors, self); },
          "(N, 3) float32 RGB in [0, 1], (0, 3) when the format has none")
      .def_property_readonly(
          "header", [](const io::LasCloud& c) { return LasHeaderDict(c.header); },
          "header fields (version, point_format, scale, offset, bounds, epsg, units, ...)")
      .def("__len__", &io::LasCloud::size)
      .def(
          "to_point_cloud",
          [](const io::LasCloud& c) {
            PointCloud cloud;
            cloud.points = c.points;
            cloud.colors = c.colors;
            return cloud;
          },
          "A PointCloud of the local points (and colours).");
  m.def(
      "read_las",
      [](const fs::path& path, const py::handle& origin) {
        io::LasReadConfig c;
        if (!origin.is_none()) c.origin = Vector3FromObject(origin, "origin");
        py::gil_scoped_release release;
        return io::ReadLas(path, c);
      },
      py::arg("path"), py::arg("origin") = py::none(),
      "Reads a LAS or LAZ file (LAS 1.0-1.4, LAZ pointwise and layered): a LasCloud. origin: local origin [file "
      "units], default the header minimum rounded down.");
  m.def(
      "write_las",
      [](const fs::path& path, const py::handle& cloud_obj, double scale, const py::handle& offset) {
        PointCloud storage;
        const PointCloud& cloud = CloudFromObject(cloud_obj, storage, "cloud");
        io::LasWriteConfig c;
        c.scale = Eigen::Vector3d::Constant(scale);
        if (!offset.is_none()) c.offset = Vector3FromObject(offset, "offset");
        py::gil_scoped_release release;
        io::WriteLas(path, cloud, c);
      },
      py::arg("path"), py::arg("cloud"), py::arg("scale") = 0.001, py::arg("offset") = py::none(),
      "Writes an uncompressed LAS 1.2 file (format 2 with colours, else 0) at `scale` resolution.");
  m.def(
      "convert_las",
      [](const fs::path& input, const fs::path& output) {
        py::gil_scoped_release release;
        io::WriteLasRecordsOf(input, output);
      },
      py::arg("input"), py::arg("output"), "LAZ (or LAS) to uncompressed LAS, record for record (lossless).");

  m.def("read_kitti_scan", &io::ReadKittiScan, py::arg("path"), "A KITTI velodyne .bin scan as a PointCloud.");
  m.def(
      "read_kitti_log",
      [](const fs::path& dir) {
        const io::KittiLog log = io::ReadKittiLog(dir);
        py::dict d;
        d["scan_paths"] = log.scan_paths;
        d["T_world_velo"] = PosesToArray(log.T_world_velo);
        d["T_world_cam"] = PosesToArray(log.T_world_cam);
        d["T_cam_velo"] = log.T_cam_velo ? py::object(PoseToArray(*log.T_cam_velo)) : py::none();
        return d;
      },
      py::arg("dir"), "A KITTI odometry folder: dict of scan_paths, T_world_velo (N, 4, 4), T_world_cam, T_cam_velo.");
  m.def(
      "read_tum_trajectory", [](const fs::path& p) { return TrajectoryTuple(io::ReadTumTrajectory(p)); },
      py::arg("path"), "TUM trajectory: (timestamps (N,) float64, poses (N, 4, 4)).");
  m.def(
      "read_kitti_trajectory", [](const fs::path& p) { return TrajectoryTuple(io::ReadKittiTrajectory(p)); },
      py::arg("path"), "KITTI poses file: (line indices (N,), poses (N, 4, 4)).");
  m.def(
      "write_tum_trajectory",
      [](const fs::path& p, const py::handle& t, const py::handle& poses) {
        io::WriteTumTrajectory(p, TrajectoryFrom(t, poses));
      },
      py::arg("path"), py::arg("timestamps"), py::arg("poses"), "Writes a TUM trajectory (17 significant digits).");
  m.def(
      "write_kitti_trajectory",
      [](const fs::path& p, const py::handle& poses) {
        io::WriteKittiTrajectory(p, TrajectoryFrom(py::none(), poses));
      },
      py::arg("path"), py::arg("poses"), "Writes a KITTI poses file (bit-exact round trip).");
  m.def(
      "read_pose_matrix", [](const fs::path& p) { return PoseToArray(io::ReadPoseMatrix(p)); }, py::arg("path"),
      "A 4x4 row-major text matrix (e.g. a 7-Scenes pose, relative.txt).");
  m.def(
      "write_pose_matrix",
      [](const fs::path& p, const py::handle& T) { io::WritePoseMatrix(p, PoseFromObject(T, "T")); }, py::arg("path"),
      py::arg("T"), "Writes a 4x4 matrix as text (17 significant digits).");
  m.def(
      "read_imu_csv",
      [](const fs::path& p, double max_gap_factor) {
        io::ImuCsvOptions o;
        o.max_gap_factor = max_gap_factor;
        io::ImuLog log = io::ReadEurocImuCsv(p, o);
        const auto n = static_cast<py::ssize_t>(log.size());
        // Eigen is column-major: the (N, 6) C-order result is a transposing copy (48 bytes a sample).
        py::array_t<double> samples({n, py::ssize_t{6}});
        auto w = samples.mutable_unchecked<2>();
        for (py::ssize_t i = 0; i < n; ++i)
          for (int c = 0; c < 6; ++c) w(i, c) = log.samples(i, c);
        return py::make_tuple(OwningArray(std::move(log.timestamps_ns), {n}), samples);
      },
      py::arg("path"), py::arg("max_gap_factor") = 1.5,
      "A EuRoC imu0/data.csv: (timestamps_ns (N,) int64, samples (N, 6) float64: gyro xyz [rad/s], accel xyz "
      "[m/s^2]).");
  m.def(
      "write_imu_csv",
      [](const fs::path& p, const std::vector<std::int64_t>& timestamps_ns, const py::handle& samples) {
        io::ImuLog log;
        log.timestamps_ns = timestamps_ns;
        log.samples = MatrixFromArray(samples, "samples", 6);
        io::WriteEurocImuCsv(p, log);
      },
      py::arg("path"), py::arg("timestamps_ns"), py::arg("samples"), "Writes a EuRoC IMU csv (reads back exactly).");
}

}  // namespace voxfuse::python
