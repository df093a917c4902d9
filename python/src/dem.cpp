// Elevation maps: fusing points, the DEM of a volume, layers as north-up 2D arrays, GeoTIFF / PNG / .vdb files.
#include "bindings.hpp"
#include "common.hpp"

#include <voxfuse/fusion/dem_from_volume.hpp>
#include <voxfuse/fusion/elevation_grids.hpp>
#include <voxfuse/fusion/elevation_integration.hpp>
#include <voxfuse/io/dem_io.hpp>
#include <voxfuse/io/geotiff.hpp>

#include <pybind11/stl.h>

#include <cmath>
#include <limits>

namespace voxfuse::python {
namespace {

ElevationMap MakeMap(double cell_size, const py::handle& origin, const std::string& units) {
  ElevationMapConfig c;
  c.cell_size_m = cell_size;
  if (!origin.is_none()) c.origin_world = Vector3FromObject(origin, "origin");
  c.units = units;
  Require(cell_size > 0 && std::isfinite(cell_size), "ElevationMap: cell_size must be positive");
  return ElevationMap(c);
}

py::dict StatsDict(const CloudIntegrationStats& s) {
  py::dict d;
  d["points_in"] = s.points_in;
  d["points_fused"] = s.points_fused;
  d["points_gated"] = s.points_gated;
  d["points_dropped"] = s.points_dropped;
  d["cells_touched"] = s.cells_touched;
  d["cells_created"] = s.cells_created;
  return d;
}

py::dict Integrate(ElevationMap& map, const py::handle& points, const py::handle& T, double timestamp, double noise_a,
                   double noise_b, double gate_mahalanobis, int gate_min_count, double gate_floor, double min_range,
                   double max_range, const py::handle& sensor_origin, int num_threads) {
  PointCloud storage;
  const PointCloud& cloud = CloudFromObject(points, storage, "points");
  const Pose T_world_sensor = PoseFromObject(T, "T_world_sensor");
  CloudIntegrationConfig c;
  c.noise_a_m = noise_a;
  c.noise_b = noise_b;
  c.gate_mahalanobis = gate_mahalanobis;
  c.gate_min_count = gate_min_count;
  c.gate_floor_m = gate_floor;
  c.min_range_m = min_range;
  c.max_range_m = max_range;
  if (!sensor_origin.is_none()) c.sensor_origin_world = Vector3FromObject(sensor_origin, "sensor_origin");
  c.num_threads = num_threads;
  CloudIntegrationStats stats;
  {
    py::gil_scoped_release release;
    stats = IntegrateCloud(map, cloud, T_world_sensor, timestamp, c);
  }
  return StatsDict(stats);
}

/// Per-cell arrays in insertion order (cells()[q] at keys()[q]).
py::dict Cells(const ElevationMap& map) {
  const size_t n = map.size();
  std::vector<std::int32_t> i(n), j(n);
  std::vector<float> mean(n), variance(n), lo(n), hi(n);
  std::vector<std::uint32_t> count(n), gated(n);
  std::vector<double> time(n);
  for (size_t q = 0; q < n; ++q) {
    const ElevationCell& c = map.cells()[q];
    i[q] = map.keys()[q].i;
    j[q] = map.keys()[q].j;
    mean[q] = c.mean_m;
    variance[q] = c.variance_m2;
    lo[q] = c.min_m;
    hi[q] = c.max_m;
    count[q] = c.count;
    gated[q] = c.gated;
    time[q] = c.time_s;
  }
  const auto rows = static_cast<py::ssize_t>(n);
  py::dict d;
  d["i"] = OwningArray(std::move(i), {rows});
  d["j"] = OwningArray(std::move(j), {rows});
  d["mean"] = OwningArray(std::move(mean), {rows});
  d["variance"] = OwningArray(std::move(variance), {rows});
  d["min"] = OwningArray(std::move(lo), {rows});
  d["max"] = OwningArray(std::move(hi), {rows});
  d["count"] = OwningArray(std::move(count), {rows});
  d["gated"] = OwningArray(std::move(gated), {rows});
  d["time"] = OwningArray(std::move(time), {rows});
  return d;
}

/// The layers as north-up rasters over the map's cell bounds (row 0 = largest j, column 0 = smallest i), as the
/// GeoTIFF writer lays them out. Unobserved cells: NaN (float layers), 0 (counts).
py::dict Layers(const ElevationMap& map) {
  Require(!map.empty(), "ElevationMap.layers: the map has no cells");
  const CellBounds b = map.Bounds();
  const py::ssize_t w = b.i_max - b.i_min + 1, h = b.j_max - b.j_min + 1;
  const size_t pixels = static_cast<size_t>(w) * static_cast<size_t>(h);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<double> elevation(pixels, std::numeric_limits<double>::quiet_NaN());
  std::vector<float> mean(pixels, nan), variance(pixels, nan), lo(pixels, nan), hi(pixels, nan);
  std::vector<std::uint32_t> count(pixels, 0), gated(pixels, 0);
  std::vector<double> time(pixels, std::numeric_limits<double>::quiet_NaN());
  const double oz = map.origin_world().z();
  for (size_t q = 0; q < map.size(); ++q) {
    const CellKey& k = map.keys()[q];
    const ElevationCell& c = map.cells()[q];
    const size_t p = static_cast<size_t>(b.j_max - k.j) * static_cast<size_t>(w) + static_cast<size_t>(k.i - b.i_min);
    count[p] = c.count;
    gated[p] = c.gated;
    time[p] = c.time_s;
    lo[p] = c.min_m;
    hi[p] = c.max_m;
    if (c.count > 0) {
      mean[p] = c.mean_m;
      variance[p] = c.variance_m2;
      elevation[p] = oz + static_cast<double>(c.mean_m);
    }
  }
  const double cs = map.cell_size_m();
  const Eigen::Vector3d o = map.origin_world();
  py::dict d;
  d["elevation"] = OwningArray(std::move(elevation), {h, w});
  d["mean"] = OwningArray(std::move(mean), {h, w});
  d["variance"] = OwningArray(std::move(variance), {h, w});
  d["min"] = OwningArray(std::move(lo), {h, w});
  d["max"] = OwningArray(std::move(hi), {h, w});
  d["count"] = OwningArray(std::move(count), {h, w});
  d["gated"] = OwningArray(std::move(gated), {h, w});
  d["time"] = OwningArray(std::move(time), {h, w});
  d["cell_size"] = cs;
  d["origin"] = OwningArray(std::vector<double>{o.x(), o.y(), o.z()}, {3});
  d["i_min"] = b.i_min;
  d["j_max"] = b.j_max;
  d["top_left_x"] = o.x() + b.i_min * cs;
  d["top_left_y"] = o.y() + (b.j_max + 1) * cs;
  d["geotransform"] = py::make_tuple(o.x() + b.i_min * cs, cs, 0.0, o.y() + (b.j_max + 1) * cs, 0.0, -cs);
  d["units"] = map.config().units;
  return d;
}

io::DemRaster Raster(const ElevationMap& map, int epsg) {
  py::gil_scoped_release release;
  return io::DemRasterFromGrids(ElevationMapToGrids(map), epsg);
}

py::dict GeoRasterDict(io::GeoRaster&& r) {
  py::list bands;
  for (auto& band : r.bands) bands.append(OwningArray(std::move(band), {r.height, r.width}));
  py::dict d;
  d["bands"] = bands;
  d["width"] = r.width;
  d["height"] = r.height;
  d["top_left_x"] = r.top_left_x;
  d["top_left_y"] = r.top_left_y;
  d["pixel_size_x"] = r.pixel_size_x;
  d["pixel_size_y"] = r.pixel_size_y;
  d["geotransform"] = py::make_tuple(r.top_left_x, r.pixel_size_x, 0.0, r.top_left_y, 0.0, -r.pixel_size_y);
  d["nodata"] = r.nodata;
  d["epsg"] = r.epsg;
  d["linear_unit"] = r.linear_unit;
  return d;
}

}  // namespace

void BindDem(py::module_& m) {
  py::class_<ElevationMap>(m, "ElevationMap",
                           "A sparse 2.5D elevation map: square cells (i, j) covering [ox + i c, ox + (i+1) c) x "
                           "[oy + j c, oy + (j+1) c), heights stored relative to the origin's z (float32), so "
                           "georeferenced coordinates keep sub-millimetre precision.")
      .def(py::init(&MakeMap), py::arg("cell_size") = 0.1, py::arg("origin") = py::none(), py::arg("units") = "m",
           "cell_size: cell edge [m]; origin: local origin in world coordinates (default: the first point, snapped "
           "to the cell size in x, y and to a whole metre in z).")
      .def("integrate", &Integrate, py::arg("points"), py::arg("T_world_sensor") = py::none(),
           py::arg("timestamp") = 0.0, py::arg("noise_a") = 0.0, py::arg("noise_b") = 0.0,
           py::arg("gate_mahalanobis") = 4.0, py::arg("gate_min_count") = 3, py::arg("gate_floor") = 0.05,
           py::arg("min_range") = 0.0, py::arg("max_range") = std::numeric_limits<double>::infinity(),
           py::arg("sensor_origin") = py::none(), py::arg("num_threads") = 0,
           "Fuses points (N, 3 float64, or a PointCloud) seen from T_world_sensor (default identity: points in "
           "world coordinates) into the cells: Welford mean/variance (noise 0) or a Kalman filter with "
           "sigma(r) = noise_a + noise_b r, Mahalanobis gate. Returns a dict of counts.")
      .def_property_readonly("cell_size", &ElevationMap::cell_size_m, "cell edge [m]")
      .def_property_readonly("has_origin", &ElevationMap::has_origin)
      .def_property_readonly(
          "origin",
          [](const ElevationMap& map) {
            const Eigen::Vector3d o = map.origin_world();
            return OwningArray(std::vector<double>{o.x(), o.y(), o.z()}, {3});
          },
          "local origin in world coordinates (float64, exact)")
      .def_property_readonly("units", [](const ElevationMap& map) { return map.config().units; })
      .def_property_readonly("memory_bytes", &ElevationMap::MemoryBytes)
      .def_property_readonly(
          "bounds",
          [](const ElevationMap& map) {
            const CellBounds b = map.Bounds();
            return py::make_tuple(b.i_min, b.i_max, b.j_min, b.j_max);
          },
          "inclusive cell index bounds (i_min, i_max, j_min, j_max)")
      .def("__len__", &ElevationMap::size)
      .def("cells", &Cells,
           "Every cell in insertion order as a dict of 1D arrays: i, j (int32), mean, variance, min, max (float32, "
           "heights relative to origin z), count, gated (uint32), time (float64).")
      .def("layers", &Layers,
           "The layers as north-up 2D arrays over the cell bounds (row 0 = northmost cells, column 0 = westmost), "
           "as in the GeoTIFF: elevation (float64 world z), mean, variance, min, max (float32, relative to origin "
           "z), count, gated (uint32), time; NaN / 0 where unobserved. With the georeference: cell_size, origin, "
           "top_left_x, top_left_y, geotransform (GDAL order), units, i_min, j_max.")
      .def(
          "sample",
          [](const ElevationMap& map, double x, double y) -> py::object {
            const auto z = map.SampleWorld(x, y);
            if (!z) return py::none();
            return py::float_(*z);
          },
          py::arg("x"), py::arg("y"),
          "World elevation at (x, y): bilinear between observed cell centres, else the cell's mean; None when "
          "unobserved.")
      .def("raster", &Raster, py::arg("epsg") = 0, "The C++ DEM raster (what the GeoTIFF holds): a DemRaster.")
      .def(
          "write_geotiff",
          [](const ElevationMap& map, const std::string& path, int epsg) {
            const io::DemRaster dem = Raster(map, epsg);
            py::gil_scoped_release release;
            io::WriteDemGeoTiff(path, dem);
          },
          py::arg("path"), py::arg("epsg") = 0, "GeoTIFF: band 1 elevation, band 2 variance (float32).")
      .def(
          "write_hillshade",
          [](const ElevationMap& map, const std::string& path, double azimuth, double altitude, double z_factor) {
            const io::DemRaster dem = Raster(map, 0);
            io::HillshadeConfig c;
            c.azimuth_deg = azimuth;
            c.altitude_deg = altitude;
            c.z_factor = z_factor;
            py::gil_scoped_release release;
            io::WriteHillshadePng(path, dem, c);
          },
          py::arg("path"), py::arg("azimuth") = 315.0, py::arg("altitude") = 45.0, py::arg("z_factor") = 1.0,
          "Colour hillshade preview PNG (hypsometric tint times Lambertian shading).")
      .def(
          "write_png16",
          [](const ElevationMap& map, const std::string& path) {
            const io::DemRaster dem = Raster(map, 0);
            py::gil_scoped_release release;
            io::WriteDemPng16(path, dem);
          },
          py::arg("path"), "16-bit PNG height map plus path + '.json' with its scale and offset.")
      .def(
          "save",
          [](const ElevationMap& map, const std::string& path) {
            py::gil_scoped_release release;
            io::SaveElevationGrids(ElevationMapToGrids(map), path);
          },
          py::arg("path"), "Writes the map losslessly as a .vdb file (layer grids).")
      .def_static(
          "load",
          [](const std::string& path) {
            py::gil_scoped_release release;
            return ElevationMapFromGrids(io::LoadElevationGrids(path));
          },
          py::arg("path"), "Reads a map written by save() (bit-exact layers; cells in grid order).")
      .def("__repr__", [](const ElevationMap& map) {
        return "ElevationMap(cell_size=" + std::to_string(map.cell_size_m()) + ", cells=" + std::to_string(map.size()) +
               ")";
      });

  py::class_<io::DemRaster>(m, "DemRaster", "A DEM on a north-up raster (the GeoTIFF's content).")
      .def_property_readonly(
          "elevation",
          [](py::object self) {
            auto& r = self.cast<io::DemRaster&>().raster;
            return py::array(py::dtype::of<float>(), {r.height, r.width}, r.bands[0].data(), self);
          },
          "(H, W) float32 world elevation, nodata where unobserved (view)")
      .def_property_readonly(
          "variance",
          [](py::object self) {
            auto& r = self.cast<io::DemRaster&>().raster;
            return py::array(py::dtype::of<float>(), {r.height, r.width}, r.bands[1].data(), self);
          },
          "(H, W) float32 variance [m^2], nodata where unobserved (view)")
      .def_property_readonly("nodata", [](const io::DemRaster& d) { return d.raster.nodata; })
      .def_property_readonly("top_left_x", [](const io::DemRaster& d) { return d.raster.top_left_x; })
      .def_property_readonly("top_left_y", [](const io::DemRaster& d) { return d.raster.top_left_y; })
      .def_property_readonly("pixel_size", [](const io::DemRaster& d) { return d.raster.pixel_size_x; })
      .def_property_readonly("epsg", [](const io::DemRaster& d) { return d.raster.epsg; })
      .def_readonly("min_elevation", &io::DemRaster::min_elevation)
      .def_readonly("max_elevation", &io::DemRaster::max_elevation)
      .def_readonly("observed_cells", &io::DemRaster::observed_cells);

  m.def(
      "dem_from_volume",
      [](const Volume& volume, double cell_size, float min_weight, const py::handle& origin, int num_threads) {
        DemFromVolumeConfig c;
        c.cell_size_m = cell_size;
        c.min_weight = min_weight;
        if (!origin.is_none()) c.origin_world = Vector3FromObject(origin, "origin");
        c.num_threads = num_threads;
        py::gil_scoped_release release;
        return DemFromVolume(volume, c);
      },
      py::arg("volume"), py::arg("cell_size") = 0.0, py::arg("min_weight") = 1.0f, py::arg("origin") = py::none(),
      py::arg("num_threads") = 0,
      "ElevationMap of a TSDF: the highest observed zero crossing (solid below, free above) of every voxel column; "
      "cell_size 0 = the voxel size.");
  m.def(
      "read_geotiff", [](const std::string& path) { return GeoRasterDict(io::ReadGeoTiff(path)); }, py::arg("path"),
      "Reads an uncompressed float32 GeoTIFF: a dict with bands (list of (H, W) float32), georeference "
      "(top_left_x, top_left_y, pixel_size_x, pixel_size_y, geotransform), nodata, epsg, linear_unit.");
}

}  // namespace voxfuse::python
