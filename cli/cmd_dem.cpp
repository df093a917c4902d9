// voxfuse dem: a digital elevation map from lidar logs, LAS tiles, point clouds or a fused volume.
#include "args.hpp"
#include "command.hpp"
#include "json.hpp"
#include "progress.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/fusion/dem_from_volume.hpp>
#include <voxfuse/fusion/elevation_grids.hpp>
#include <voxfuse/fusion/elevation_integration.hpp>
#include <voxfuse/io/dem_io.hpp>
#include <voxfuse/io/kitti.hpp>
#include <voxfuse/io/las.hpp>
#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/io/vdb_io.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>

namespace voxfuse::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string UnitCode(const io::LasHeaderInfo& header) {
  if (!header.horizontal_unit) return "m";
  const double m = header.horizontal_unit->metres_per_unit;
  if (std::abs(m - 1200.0 / 3937.0) < 1e-9) return "us-ft";
  if (std::abs(m - 0.3048) < 1e-9) return "ft";
  if (std::abs(m - 1.0) < 1e-9) return "m";
  throw Error("LAS horizontal unit '" + header.horizontal_unit->name + "' is not m, ft or us-ft");
}

/// Fusion totals; seconds counts IntegrateCloud only (not file reading).
struct Totals {
  size_t points = 0;
  size_t gated = 0;
  double seconds = 0.0;
};

void Fuse(ElevationMap& map, const PointCloud& cloud, const Pose& T, double time_s,
          const CloudIntegrationConfig& config, Totals& totals) {
  const auto start = Clock::now();
  const CloudIntegrationStats stats = IntegrateCloud(map, cloud, T, time_s, config);
  totals.seconds += std::chrono::duration<double>(Clock::now() - start).count();
  totals.points += stats.points_fused + stats.points_gated;
  totals.gated += stats.points_gated;
}

int Run(const std::vector<std::string>& raw) {
  Args args(
      "voxfuse dem (--kitti DIR | --las FILE... | --cloud FILE... | --map MAP.vdb) --cell M --out DIR [--json]",
      {{"kitti", "KITTI-style log folder (velodyne/*.bin, poses)", true, false, ""},
       {"las", "LAS or LAZ tile (1.0-1.4), repeatable", true, true, ""},
       {"cloud", "PCD or PLY cloud in world coordinates, repeatable", true, true, ""},
       {"map", "a fused TSDF volume (.vdb: DEM from its zero crossings) or a saved DEM (dem.vdb)", true, false, ""},
       {"cell", "DEM cell size in the input's horizontal unit (m, or ft for a feet LAS)", true, false, ""},
       {"max-raster-cells", "refuse a raster of more cells than this (before allocating it)", true, false,
        std::to_string(io::kDefaultMaxDemRasterCells)},
       {"class", "LAS only: keep points of this ASPRS class (2 = ground)", true, false, ""},
       {"out", "output folder (created): dem.tif, dem.png (+ .json scale), hillshade.png, dem.vdb", true, false, ""},
       {"epsg", "projected CRS code for the GeoTIFF", true, false, "from the LAS header, else user-defined"},
       {"noise-a", "range noise sigma(r) = a + b r [m]; 0 and 0 = Welford statistics", true, false, "0"},
       {"noise-b", "range noise slope [m/m]", true, false, "0"},
       {"max-range", "KITTI/cloud: drop points farther from the sensor [m] (default: keep all)", true, false, ""},
       {"min-weight", "--map volume: weight needed on both sides of a crossing", true, false, "1"},
       {"threads", "OpenMP threads, 0 = all", true, false, "0"},
       {"json", "print one JSON object", false, false, ""}},
      raw);
  if (args.help()) {
    std::cout << "Builds a digital elevation map (mean, variance, count, min, max per cell) and writes a GeoTIFF\n"
                 "(band 1 elevation, band 2 variance), a 16-bit PNG height map with its scale, a hillshade preview\n"
                 "and the map itself (dem.vdb, lossless).\n\n"
              << args.HelpText();
    return 0;
  }
  const int sources = args.Has("kitti") + args.Has("las") + args.Has("cloud") + args.Has("map");
  if (sources != 1) throw UsageError("give exactly one of --kitti, --las, --cloud, --map");
  const double cell = args.GetPositive("cell");
  // OpenVDB's transforms need scales above 1e-6; a cell beyond 1e6 units holds a continent.
  if (!(cell >= 1e-4 && cell <= 1e6)) throw UsageError("--cell must be in [1e-4, 1e6], got " + args.Get("cell"));
  const long max_raster_cells = args.GetInt("max-raster-cells");
  if (max_raster_cells < 1) throw UsageError("--max-raster-cells must be >= 1");
  const fs::path out = args.Get("out");
  if (args.Has("class") && !args.Has("las")) throw UsageError("--class applies to --las input only");
  CloudIntegrationConfig config;
  config.noise_a_m = args.GetDouble("noise-a");
  config.noise_b = args.GetDouble("noise-b");
  config.num_threads = static_cast<int>(args.GetInt("threads"));
  if (args.Has("max-range")) config.max_range_m = args.GetPositive("max-range");
  const long epsg_flag = args.Has("epsg") ? args.GetInt("epsg") : 0;
  // GeoTIFF's ProjectedCSTypeGeoKey holds EPSG codes 1024-32766 (32767 = user-defined); 0 = from the input.
  if (epsg_flag != 0 && (epsg_flag < 1024 || epsg_flag > 32767))
    throw UsageError("--epsg must be an EPSG code in 1024..32767, got " + std::to_string(epsg_flag));
  int epsg = static_cast<int>(epsg_flag);
  if (args.Has("class") && (args.GetInt("class") < 0 || args.GetInt("class") > 255))
    throw UsageError("--class must be an ASPRS class in 0..255, got " + args.Get("class"));
  PrepareOutputDir(out);  // before the work: a read-only or file --out fails now

  ElevationMapConfig map_config;
  map_config.cell_size_m = cell;
  ElevationMap map(map_config);
  Totals totals;
  std::string source;
  if (args.Has("kitti")) {
    source = "kitti";
    const io::KittiLog log = io::ReadKittiLog(args.Get("kitti"));
    ProgressBar bar("dem", log.scan_paths.size());
    for (size_t k = 0; k < log.scan_paths.size(); ++k) {
      Fuse(map, io::ReadKittiScan(log.scan_paths[k]), log.T_world_velo[k], static_cast<double>(k), config, totals);
      bar.Update(k + 1);
    }
  } else if (args.Has("las")) {
    source = "las";
    const auto files = args.All("las");
    const long keep = args.Has("class") ? args.GetInt("class") : -1;
    io::LasStreamConfig stream;
    stream.num_threads = config.num_threads;
    for (const auto& file : files) {
      // Batch by batch (a few LAZ chunks, or 64k LAS records): a tile never sits in memory whole. Each cell fuses
      // its points in file order, so the map equals fusing the whole tile at once.
      io::LasPointReader reader(file, stream);
      const Eigen::Vector3d origin = reader.origin();
      if (!map.has_origin()) {
        // Local origin and unit of the first tile; later tiles are placed relative to it in double.
        map_config.origin_world = origin.array().floor().matrix();
        map_config.units = UnitCode(reader.header());
        map = ElevationMap(map_config);
        if (!args.Has("epsg")) epsg = reader.header().epsg;
      }
      io::LasCloud batch;
      PointCloud cloud;  // relative to the tile's origin; the pose adds it back in double
      while (reader.Next(batch)) {
        cloud.points.clear();
        for (size_t q = 0; q < batch.size(); ++q)
          if (keep < 0 || batch.classification[q] == keep) cloud.points.push_back(batch.points[q]);
        Fuse(map, cloud, Pose(Eigen::Translation3d(origin)), 0.0, config, totals);
      }
    }
  } else if (args.Has("cloud")) {
    source = "cloud";
    for (const auto& file : args.All("cloud")) {
      const PointCloud cloud = io::ReadPointCloud(file);
      CloudIntegrationConfig c = config;
      if (cloud.T_cloud_sensor) c.sensor_origin_world = cloud.T_cloud_sensor->translation();
      Fuse(map, cloud, Pose::Identity(), 0.0, c, totals);
    }
  } else {
    source = "map";
    const fs::path file = args.Get("map");
    const auto start = Clock::now();
    try {
      map = ElevationMapFromGrids(io::LoadElevationGrids(file));
    } catch (const Error&) {  // not a saved DEM: a TSDF volume
      DemFromVolumeConfig dc;
      dc.cell_size_m = cell;
      dc.min_weight = static_cast<float>(args.GetDouble("min-weight"));
      dc.num_threads = config.num_threads;
      map = DemFromVolume(io::LoadVolume(file), dc);
    }
    totals.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    for (const auto& c : map.cells()) totals.points += c.count;
  }
  if (map.empty()) {
    std::string inputs;
    for (const char* flag : {"kitti", "las", "cloud", "map"})
      for (const auto& f : args.All(flag)) inputs += (inputs.empty() ? "" : ", ") + f;
    throw Error("voxfuse dem: no point of " + inputs + " fell on the map (non-finite, beyond --max-range, or " +
                "filtered by --class)");
  }

  // The raster spans the observed cells' box; refuse an absurd one before its grids and bands are built (sparse
  // cells far apart cost a grid leaf each).
  std::int64_t i0 = map.keys().front().i, i1 = i0, j0 = map.keys().front().j, j1 = j0;
  for (const auto& k : map.keys()) i0 = std::min<std::int64_t>(i0, k.i), i1 = std::max<std::int64_t>(i1, k.i),
                                    j0 = std::min<std::int64_t>(j0, k.j), j1 = std::max<std::int64_t>(j1, k.j);
  if (static_cast<double>(i1 - i0 + 1) * static_cast<double>(j1 - j0 + 1) > static_cast<double>(max_raster_cells))
    throw Error("voxfuse dem: --cell " + args.Get("cell") + " gives a raster of " + std::to_string(i1 - i0 + 1) +
                " x " + std::to_string(j1 - j0 + 1) + " cells, more than --max-raster-cells " +
                std::to_string(max_raster_cells) + " (larger cells, or tiles)");
  fs::create_directories(out);
  const openvdb::GridPtrVec grids = ElevationMapToGrids(map);
  const io::DemRaster dem = io::DemRasterFromGrids(grids, epsg, static_cast<size_t>(max_raster_cells));
  io::WriteDemGeoTiff(out / "dem.tif", dem);
  io::WriteDemPng16(out / "dem.png", dem);
  io::WriteHillshadePng(out / "hillshade.png", dem);
  io::SaveElevationGrids(grids, out / "dem.vdb");

  const double pps = totals.seconds > 0 ? totals.points / totals.seconds : 0.0;
  if (args.Has("json")) {
    JsonObject json;
    json.Add("source", source)
        .Add("cell_size", cell)
        .Add("units", map.config().units)
        .Add("cells", map.size())
        .Add("points", totals.points)
        .Add("points_gated", totals.gated)
        .Add("points_per_second", pps)
        .Add("elevation_min", dem.min_elevation)
        .Add("elevation_max", dem.max_elevation)
        .Add("memory_bytes", map.MemoryBytes())
        .Add("bytes_per_cell", static_cast<double>(map.MemoryBytes()) / map.size())
        .Add("width", dem.raster.width)
        .Add("height", dem.raster.height)
        .Add("top_left_x", dem.raster.top_left_x)
        .Add("top_left_y", dem.raster.top_left_y)
        .Add("epsg", epsg)
        .Add("out", out.string());
    std::cout << json.str() << "\n";
  } else {
    std::cout << "cells        " << map.size() << " (" << dem.raster.width << " x " << dem.raster.height << " raster, "
              << cell << " " << map.config().units << ")\n"
              << "points       " << totals.points << " (" << totals.gated << " gated as outliers), " << pps / 1e6
              << " M points/s\n"
              << "elevation    " << dem.min_elevation << " .. " << dem.max_elevation << " " << map.config().units
              << "\n"
              << "memory       " << map.MemoryBytes() / 1024.0 << " KiB\n"
              << "wrote        " << (out / "dem.tif").string() << ", dem.png, dem.png.json, hillshade.png, dem.vdb\n";
  }
  return 0;
}

const bool kRegistered = RegisterCommand(
    {"dem", "digital elevation map (GeoTIFF, PNG, hillshade) from lidar, LAS, clouds or a volume", Run});

}  // namespace
}  // namespace voxfuse::cli
