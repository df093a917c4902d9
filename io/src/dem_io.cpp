#include <voxfuse/io/dem_io.hpp>

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/types.hpp>
#include <voxfuse/io/atomic_file.hpp>
#include <voxfuse/io/image_io.hpp>

#include "vdb_check.hpp"

#include <openvdb/io/File.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace voxfuse::io {
namespace {

openvdb::FloatGrid::Ptr Layer(const openvdb::GridPtrVec& grids, const std::string& name) {
  for (const auto& g : grids)
    if (g && g->getName() == name)
      if (auto typed = openvdb::gridPtrCast<openvdb::FloatGrid>(g)) return typed;
  throw Error("elevation map: float layer '" + name + "' is missing");
}

std::string Number(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

}  // namespace

DemRaster DemRasterFromGrids(const openvdb::GridPtrVec& grids, int epsg, std::size_t max_cells) {
  const auto mean = Layer(grids, "mean_m");
  const auto variance = Layer(grids, "variance_m2");
  const auto cell_meta = mean->getMetadata<openvdb::DoubleMetadata>("cell_size_m");
  const auto origin_meta = mean->getMetadata<openvdb::Vec3DMetadata>("origin_world");
  const auto units_meta = mean->getMetadata<openvdb::StringMetadata>("units");
  Require(cell_meta && origin_meta, "elevation map: 'mean_m' lacks the cell_size_m/origin_world metadata");
  Require(mean->activeVoxelCount() > 0, "elevation map: no observed cell to rasterise");
  const double c = cell_meta->value();
  const openvdb::Vec3d o = origin_meta->value();
  const openvdb::CoordBBox box = mean->evalActiveVoxelBoundingBox();
  const double cells = static_cast<double>(box.dim().x()) * static_cast<double>(box.dim().y());
  if (cells > static_cast<double>(max_cells))
    throw Error("elevation map: raster of " + std::to_string(box.dim().x()) + " x " + std::to_string(box.dim().y()) +
                " cells exceeds the limit of " + std::to_string(max_cells) + " cells (larger cells, or tiles)");
  DemRaster dem;
  GeoRaster& r = dem.raster;
  r.width = box.dim().x();
  r.height = box.dim().y();
  r.pixel_size_x = r.pixel_size_y = c;
  r.top_left_x = o.x() + box.min().x() * c;        // west edge of the westmost cell
  r.top_left_y = o.y() + (box.max().y() + 1) * c;  // north edge of the northmost cell
  r.epsg = epsg;
  r.linear_unit = units_meta ? units_meta->value() : "m";
  const size_t pixels = static_cast<size_t>(r.width) * r.height;
  r.bands.assign(2, std::vector<float>(pixels, r.nodata));
  dem.min_elevation = std::numeric_limits<double>::infinity();
  dem.max_elevation = -dem.min_elevation;
  auto a_var = variance->getConstAccessor();
  for (auto it = mean->cbeginValueOn(); it; ++it) {
    const openvdb::Coord ijk = it.getCoord();
    const size_t col = static_cast<size_t>(ijk.x() - box.min().x());
    const size_t row = static_cast<size_t>(box.max().y() - ijk.y());
    const double z = o.z() + static_cast<double>(*it);
    r.bands[0][row * r.width + col] = static_cast<float>(z);
    r.bands[1][row * r.width + col] = a_var.getValue(ijk);
    dem.min_elevation = std::min(dem.min_elevation, z);
    dem.max_elevation = std::max(dem.max_elevation, z);
    ++dem.observed_cells;
  }
  return dem;
}

void SaveElevationGrids(const openvdb::GridPtrVec& grids, const std::filesystem::path& file) {
  try {
    Layer(grids, "mean_m");
  } catch (const Error& e) {
    throw Error(file.string() + ": " + e.what());
  }
  WriteAtomically(file, [&](const std::filesystem::path& temporary) {
    try {
      openvdb::MetaMap meta;  // sealed like a map (vdb_check.hpp)
      meta.insertMeta(detail::kVdbChecksumField, openvdb::Int64Metadata(0));
      openvdb::io::File vdb(temporary.string());
      vdb.write(grids, meta);
      vdb.close();
      detail::SealVdbFile(temporary);
    } catch (const openvdb::Exception& e) {
      throw Error(file.string() + ": cannot write elevation map: " + e.what());
    }
  });
}

openvdb::GridPtrVec LoadElevationGrids(const std::filesystem::path& file) {
  openvdb::initialize();
  Require(std::filesystem::is_regular_file(file), file.string() + ": elevation map file not found");
  detail::CheckVdbFile(file);
  openvdb::GridPtrVecPtr grids;
  try {
    openvdb::io::File vdb(file.string());
    vdb.open();
    grids = vdb.getGrids();
    vdb.close();
  } catch (const std::exception& e) {
    throw Error(file.string() + ": not a readable VDB file: " + e.what());
  }
  try {
    const auto mean = Layer(*grids, "mean_m");
    Require(mean->getMetadata<openvdb::BoolMetadata>("voxfuse_dem") != nullptr, "'mean_m' lacks voxfuse_dem");
  } catch (const Error& e) {
    throw Error(file.string() + ": not a voxfuse elevation map (" + e.what() + ")");
  }
  return *grids;
}

void WriteDemGeoTiff(const std::filesystem::path& file, const DemRaster& dem) { WriteGeoTiff(file, dem.raster); }

void WriteDemPng16(const std::filesystem::path& file, const DemRaster& dem) {
  const GeoRaster& r = dem.raster;
  Require(dem.observed_cells > 0, file.string() + ": DEM has no observed cell");
  const double range = dem.max_elevation - dem.min_elevation;
  const double scale = std::max(0.001, range / 65534.0);
  const double offset = dem.min_elevation - scale;  // v = 1 is the lowest cell, 0 stays "unobserved"
  // WriteDepthPng16 stores round(d * depth_scale) with 0 = invalid: d = z - offset >= scale keeps v >= 1.
  DepthImage image(r.width, r.height, 0.0f);
  for (size_t q = 0; q < image.data.size(); ++q) {
    const float z = r.bands[0][q];
    if (z != r.nodata && std::isfinite(z)) image.data[q] = static_cast<float>(z - offset);
  }
  WriteDepthPng16(file, image, 1.0 / scale);
  std::ostringstream json;
  json << "{\"scale\": " << Number(scale) << ", \"offset\": " << Number(offset)
       << ", \"formula\": \"z = offset + value * scale\", \"nodata\": 0, \"units\": \"" << r.linear_unit
       << "\", \"top_left_x\": " << Number(r.top_left_x) << ", \"top_left_y\": " << Number(r.top_left_y)
       << ", \"cell_size\": " << Number(r.pixel_size_x) << ", \"width\": " << r.width << ", \"height\": " << r.height
       << "}\n";
  WriteFileAtomically(file.string() + ".json", json.str());
}

void WriteHillshadePng(const std::filesystem::path& file, const DemRaster& dem, const HillshadeConfig& config) {
  const GeoRaster& r = dem.raster;
  Require(dem.observed_cells > 0, file.string() + ": DEM has no observed cell");
  const auto at = [&](int x, int y) -> double {
    if (x < 0 || y < 0 || x >= r.width || y >= r.height) return NAN;
    const float z = r.bands[0][static_cast<size_t>(y) * r.width + x];
    return z == r.nodata ? NAN : static_cast<double>(z);
  };
  // Derivative along one axis: central difference, one-sided at holes and borders.
  const auto derivative = [&](int x, int y, int dx, int dy, double step) {
    const double z0 = at(x, y), zp = at(x + dx, y + dy), zm = at(x - dx, y - dy);
    if (!std::isnan(zp) && !std::isnan(zm)) return (zp - zm) / (2 * step);
    if (!std::isnan(zp)) return (zp - z0) / step;
    if (!std::isnan(zm)) return (z0 - zm) / step;
    return 0.0;
  };
  const double az = config.azimuth_deg * M_PI / 180.0, alt = config.altitude_deg * M_PI / 180.0;
  const Eigen::Vector3d light(std::sin(az) * std::cos(alt), std::cos(az) * std::cos(alt), std::sin(alt));
  const double range = std::max(1e-9, dem.max_elevation - dem.min_elevation);
  RgbImage image(r.width, r.height);
  for (int y = 0; y < r.height; ++y) {
    for (int x = 0; x < r.width; ++x) {
      const double z = at(x, y);
      if (std::isnan(z)) continue;
      const double dz_east = config.z_factor * derivative(x, y, 1, 0, r.pixel_size_x);
      const double dz_north = -config.z_factor * derivative(x, y, 0, 1, r.pixel_size_y);  // rows go south
      const double shade = std::max(0.0, Eigen::Vector3d(-dz_east, -dz_north, 1.0).normalized().dot(light));
      // Hypsometric ramp: low blue-green, mid yellow-brown, high white.
      const double t = (z - dem.min_elevation) / range;
      const double red = t < 0.5 ? 0.2 + 1.2 * t : 0.8 + 0.4 * (t - 0.5);
      const double green = t < 0.5 ? 0.5 + 0.4 * t : 0.7 + 0.5 * (t - 0.5);
      const double blue = t < 0.5 ? 0.4 - 0.4 * t : 0.2 + 1.4 * (t - 0.5);
      const double k = 0.25 + 0.75 * shade;
      std::uint8_t* px = image.At(x, y);
      px[0] = static_cast<std::uint8_t>(std::clamp(255.0 * red * k, 0.0, 255.0));
      px[1] = static_cast<std::uint8_t>(std::clamp(255.0 * green * k, 0.0, 255.0));
      px[2] = static_cast<std::uint8_t>(std::clamp(255.0 * blue * k, 0.0, 255.0));
    }
  }
  WritePng(file, image);
}

}  // namespace voxfuse::io
