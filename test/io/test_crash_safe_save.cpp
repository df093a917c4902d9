// Crash-safe saves, proven: a forked child saves in a loop, alternating two distinct contents, and is killed with
// SIGKILL at random moments (seeded); after every kill the target must read back as one of the two contents,
// complete, never a mix or unreadable. Every writer that goes through WriteAtomically is covered, and the
// temporaries the killed writers leave must not pile up (the next writer removes them).
#include <voxfuse/core/error.hpp>
#include <voxfuse/fusion/elevation_grids.hpp>
#include <voxfuse/fusion/elevation_integration.hpp>
#include <voxfuse/io/atomic_file.hpp>
#include <voxfuse/io/dem_io.hpp>
#include <voxfuse/io/image_io.hpp>
#include <voxfuse/io/imu_csv.hpp>
#include <voxfuse/io/kitti.hpp>
#include <voxfuse/io/las.hpp>
#include <voxfuse/io/mesh_io.hpp>
#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/io/trajectory_io.hpp>
#include <voxfuse/io/vdb_io.hpp>
#ifdef VOXFUSE_HAVE_STEREO
#include <voxfuse/stereo/image.hpp>
#endif

#include "io_test_util.hpp"
#include "test_data.hpp"

#include <omp.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------------------------
// The writers and their two contents.

/// One writer under test. A save writes `files` (the first is the path given to `write`; the others are side
/// files it writes beside it, each atomically on its own). `identify` tells which content (0 or 1) one of those
/// files holds after reading it with voxfuse's reader, or -1 (with a reason) when it is neither or unreadable.
struct WriterCase {
  std::string name;
  std::vector<std::string> files;
  std::function<void(int variant, const fs::path& file)> write;
  std::function<int(const fs::path& file, std::string* why)> identify;
};

/// `identify` for writers whose output is byte-for-byte deterministic: the file must equal one of the two
/// reference files exactly, and voxfuse's reader must accept it.
std::function<int(const fs::path&, std::string*)> ByBytes(const fs::path& ref0, const fs::path& ref1,
                                                          std::function<void(const fs::path&)> read) {
  auto bytes = std::make_shared<std::vector<std::string>>();
  return [=](const fs::path& file, std::string* why) {
    if (bytes->empty()) {
      bytes->push_back(test::ReadBytes(ref0));
      bytes->push_back(test::ReadBytes(ref1));
      if ((*bytes)[0] == (*bytes)[1]) throw Error("test bug: the two contents of " + file.string() + " are equal");
    }
    try {
      if (read) read(file);
    } catch (const std::exception& e) {
      *why = std::string("unreadable: ") + e.what();
      return -1;
    }
    const std::string now = test::ReadBytes(file);
    for (int v = 0; v < 2; ++v)
      if (now == (*bytes)[static_cast<size_t>(v)]) return v;
    *why = "readable but neither content (" + std::to_string(now.size()) + " bytes)";
    return -1;
  };
}

/// A folder name for a case's reference files (names hold spaces, slashes and parentheses).
std::string Slug(const std::string& name) {
  std::string s;
  for (const char c : name) s += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return s;
}

std::uint64_t Fnv(std::uint64_t h, std::uint64_t v) {
  for (int b = 0; b < 8; ++b) h = (h ^ ((v >> (8 * b)) & 0xffu)) * 1099511628211ull;
  return h;
}

/// Every active voxel (coordinate and packed value) of a map, hashed.
std::uint64_t MapFingerprint(const Volume& volume) {
  std::uint64_t h = 1469598103934665603ull;
  for (auto v = volume.grid().cbeginValueOn(); v; ++v) {
    const openvdb::Coord c = v.getCoord();
    h = Fnv(h, static_cast<std::uint32_t>(c.x()));
    h = Fnv(h, static_cast<std::uint32_t>(c.y()));
    h = Fnv(h, static_cast<std::uint32_t>(c.z()));
    h = Fnv(h, static_cast<std::uint32_t>(*v));
  }
  return Fnv(h, volume.ActiveVoxelCount());
}

/// A map of `leaves` full 8^3 leaves of random distances and weights (a ~1 MB file: a save takes milliseconds).
Volume MakeMap(int variant) {
  VolumeConfig vc;
  vc.voxel_size_m = 0.05;
  vc.truncation_m = 0.15;
  Volume volume(vc);
  std::mt19937 rng(100 + variant);
  std::uniform_real_distribution<float> sdf(-0.15f, 0.15f), weight(0.5f, 60.0f);
  const int leaves = 400 + 60 * variant;
  for (int l = 0; l < leaves; ++l) {
    const openvdb::Coord origin(8 * (l % 20), 8 * (l / 20), 8 * variant);
    for (int i = 0; i < 8; ++i)
      for (int j = 0; j < 8; ++j)
        for (int k = 0; k < 8; ++k) volume.SetVoxel(origin.offsetBy(i, j, k), sdf(rng), weight(rng));
  }
  return volume;
}

ElevationMap MakeElevationMap(int variant) {
  ElevationMapConfig mc;
  mc.cell_size_m = 1.0;
  mc.origin_world = Eigen::Vector3d(500000.0, 4000000.0, 0.0);
  ElevationMap map(mc);
  PointCloud cloud;
  for (int i = 0; i < 160 + 10 * variant; ++i)
    for (int j = 0; j < 120; ++j) {
      const double x = i + 0.5, y = j + 0.5;
      cloud.points.push_back(*mc.origin_world +
                             Eigen::Vector3d(x, y, 100.0 + 3.0 * std::sin(0.05 * x + variant) + 0.02 * y));
    }
  IntegrateCloud(map, cloud, Pose::Identity(), 0.0);
  return map;
}

PointCloud MakeCloud(int variant, bool with_attributes) {
  std::mt19937 rng(200 + variant);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  PointCloud cloud;
  const int n = 20000 + 1000 * variant;
  for (int i = 0; i < n; ++i) {
    cloud.points.emplace_back(u(rng), u(rng), 0.1 * u(rng));
    if (with_attributes) {
      cloud.normals.push_back(Eigen::Vector3d(u(rng), u(rng), 20.0).normalized());
      cloud.colors.emplace_back(static_cast<float>(i % 256) / 255.0f, 0.5f, static_cast<float>(variant));
    }
  }
  return cloud;
}

TriangleMesh MakeMesh(int variant) {
  TriangleMesh mesh;
  const int n = 100 + 5 * variant;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) mesh.vertices.emplace_back(0.01 * i, 0.01 * j, 0.001 * std::sin(i + variant * j));
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      const int a = i * n + j;
      mesh.triangles.emplace_back(a, a + n, a + 1);
      mesh.triangles.emplace_back(a + 1, a + n, a + n + 1);
    }
  return mesh;
}

Trajectory MakeTrajectory(int variant) {
  Trajectory t;
  for (int i = 0; i < 500 + 20 * variant; ++i) {
    Pose p = Pose::Identity();
    p.linear() = Eigen::AngleAxisd(0.01 * i + variant, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    p.translation() = Eigen::Vector3d(0.1 * i, std::sin(0.1 * i), variant);
    t.timestamps.push_back(1000.0 + 0.1 * i);
    t.poses.push_back(p);
  }
  return t;
}

DepthImage MakeDepth(int variant) {
  std::mt19937 rng(300 + variant);
  std::uniform_real_distribution<float> z(0.3f, 6.0f);
  DepthImage depth(320, 240);
  for (float& d : depth.data) d = z(rng);
  return depth;
}

RgbImage MakeRgb(int variant) {
  std::mt19937 rng(400 + variant);
  RgbImage rgb(320, 240);
  for (auto& c : rgb.data) c = static_cast<std::uint8_t>(rng() & 0xffu);
  return rgb;
}

ImuLog MakeImu(int variant) {
  ImuLog log;
  const int n = 3000;
  log.samples.resize(n, 6);
  for (int i = 0; i < n; ++i) {
    log.timestamps_ns.push_back(1403636579758555392ll + 5000000ll * i);
    for (int c = 0; c < 6; ++c) log.samples(i, c) = std::sin(0.01 * i * (c + 1) + variant);
  }
  return log;
}

std::string MakeJson(int variant) {
  std::ostringstream s;
  s << "{\"scene\": \"terrain\", \"seed\": " << variant << ", \"parts\": [";
  for (int i = 0; i < 300; ++i) s << (i ? ", " : "") << "{\"name\": \"part" << i << "\", \"x\": " << 0.5 * i + variant << "}";
  s << "]}\n";
  return s.str();
}

/// Every writer voxfuse has that writes atomically (grep WriteAtomically / WriteFileAtomically). Composite
/// writers (WriteSevenScenesLog, WriteKittiLog: one atomic file each, through the writers below) are covered
/// file by file. `refs` is a folder for the reference outputs the byte comparisons need.
std::vector<WriterCase> OtherWriters(const fs::path& refs) {
  std::vector<WriterCase> cases;
  // Each case's reference contents go to refs/<name>/<variant>/<file>.
  auto ref = [&](const std::string& name, int variant, const std::string& file) {
    return refs / Slug(name) / std::to_string(variant) / file;
  };
  auto simple = [&](const std::string& name, const std::string& file,
                    std::function<void(int, const fs::path&)> write, std::function<void(const fs::path&)> read) {
    cases.push_back({name, {file}, write, ByBytes(ref(name, 0, file), ref(name, 1, file), read)});
  };

  // Elevation maps: the layer grids (.vdb, with a creation time, so compared by content), GeoTIFF, PNG + JSON,
  // hillshade.
  auto dem_grids = std::make_shared<std::vector<openvdb::GridPtrVec>>();
  auto dem = std::make_shared<std::vector<DemRaster>>();
  for (int v = 0; v < 2; ++v) {
    dem_grids->push_back(ElevationMapToGrids(MakeElevationMap(v)));
    dem->push_back(DemRasterFromGrids((*dem_grids)[static_cast<size_t>(v)], 32633));
  }
  cases.push_back({"DEM grids .vdb (SaveElevationGrids)",
                   {"dem.vdb"},
                   [=](int v, const fs::path& f) { SaveElevationGrids((*dem_grids)[static_cast<size_t>(v)], f); },
                   [=](const fs::path& f, std::string* why) {
                     try {
                       const DemRaster back = DemRasterFromGrids(LoadElevationGrids(f), 32633);
                       for (int v = 0; v < 2; ++v)
                         if (back.raster.bands == (*dem)[static_cast<size_t>(v)].raster.bands) return v;
                       *why = "loads but holds neither DEM";
                     } catch (const std::exception& e) {
                       *why = std::string("unreadable: ") + e.what();
                     }
                     return -1;
                   }});
  simple("DEM GeoTIFF (WriteDemGeoTiff)", "dem.tif",
         [=](int v, const fs::path& f) { WriteDemGeoTiff(f, (*dem)[static_cast<size_t>(v)]); },
         [](const fs::path& f) { ReadGeoTiff(f); });
  {
    const std::string name = "DEM 16-bit PNG + .json (WriteDemPng16)";
    auto png = ByBytes(ref(name, 0, "dem.png"), ref(name, 1, "dem.png"), [](const fs::path& f) { ReadDepthPng(f, 1.0); });
    auto json = ByBytes(ref(name, 0, "dem.png.json"), ref(name, 1, "dem.png.json"), nullptr);
    cases.push_back({name,
                     {"dem.png", "dem.png.json"},
                     [=](int v, const fs::path& f) { WriteDemPng16(f, (*dem)[static_cast<size_t>(v)]); },
                     [=](const fs::path& f, std::string* why) {
                       return f.extension() == ".json" ? json(f, why) : png(f, why);
                     }});
  }
  simple("hillshade PNG (WriteHillshadePng)", "hillshade.png",
         [=](int v, const fs::path& f) { WriteHillshadePng(f, (*dem)[static_cast<size_t>(v)]); },
         [](const fs::path& f) { ReadRgb(f); });

  // Meshes and clouds.
  auto meshes = std::make_shared<std::vector<TriangleMesh>>(std::vector<TriangleMesh>{MakeMesh(0), MakeMesh(1)});
  simple("mesh PLY (WriteMeshPly)", "mesh.ply",
         [=](int v, const fs::path& f) { WriteMeshPly((*meshes)[static_cast<size_t>(v)], f); },
         [](const fs::path& f) { ReadMesh(f); });
  auto clouds = std::make_shared<std::vector<PointCloud>>(std::vector<PointCloud>{MakeCloud(0, true), MakeCloud(1, true)});
  auto bare = std::make_shared<std::vector<PointCloud>>(std::vector<PointCloud>{MakeCloud(0, false), MakeCloud(1, false)});
  simple("cloud PLY (WritePointCloudPly)", "cloud.ply",
         [=](int v, const fs::path& f) { WritePointCloudPly(f, (*clouds)[static_cast<size_t>(v)]); },
         [](const fs::path& f) { ReadPointCloud(f); });
  simple("cloud PCD (WritePcd)", "cloud.pcd",
         [=](int v, const fs::path& f) { WritePcd(f, (*clouds)[static_cast<size_t>(v)]); },
         [](const fs::path& f) { ReadPointCloud(f); });
  simple("cloud LAS (WriteLas)", "cloud.las",
         [=](int v, const fs::path& f) { WriteLas(f, (*clouds)[static_cast<size_t>(v)]); },
         [](const fs::path& f) { ReadLas(f); });
  {
    // The record-for-record copy reads an existing LAS file: the sources are written once here.
    const std::string name = "LAS copy (WriteLasRecordsOf)";
    std::vector<fs::path> sources;
    for (int v = 0; v < 2; ++v) {
      sources.push_back(refs / ("source" + std::to_string(v) + ".las"));
      fs::create_directories(refs);
      WriteLas(sources.back(), (*bare)[static_cast<size_t>(v)]);
    }
    simple(name, "copy.las", [=](int v, const fs::path& f) { WriteLasRecordsOf(sources[static_cast<size_t>(v)], f); },
           [](const fs::path& f) { ReadLas(f); });
  }
  simple("KITTI scan .bin (WriteKittiScan)", "000000.bin",
         [=](int v, const fs::path& f) { WriteKittiScan(f, (*bare)[static_cast<size_t>(v)]); },
         [](const fs::path& f) { ReadKittiScan(f); });

  // Trajectories.
  auto trajectories =
      std::make_shared<std::vector<Trajectory>>(std::vector<Trajectory>{MakeTrajectory(0), MakeTrajectory(1)});
  simple("TUM trajectory (WriteTumTrajectory)", "trajectory.txt",
         [=](int v, const fs::path& f) { WriteTumTrajectory(f, (*trajectories)[static_cast<size_t>(v)]); },
         [](const fs::path& f) { ReadTumTrajectory(f); });
  simple("KITTI trajectory (WriteKittiTrajectory)", "poses.txt",
         [=](int v, const fs::path& f) { WriteKittiTrajectory(f, (*trajectories)[static_cast<size_t>(v)]); },
         [](const fs::path& f) { ReadKittiTrajectory(f); });
  simple("4x4 pose (WritePoseMatrix)", "frame-000000.pose.txt",
         [=](int v, const fs::path& f) { WritePoseMatrix(f, (*trajectories)[0].poses[static_cast<size_t>(7 + v)]); },
         [](const fs::path& f) { ReadPoseMatrix(f); });

  // Images.
  auto depths = std::make_shared<std::vector<DepthImage>>(std::vector<DepthImage>{MakeDepth(0), MakeDepth(1)});
  simple("depth PNG (WriteDepthPng16)", "frame-000000.depth.png",
         [=](int v, const fs::path& f) { WriteDepthPng16(f, (*depths)[static_cast<size_t>(v)], 1000.0); },
         [](const fs::path& f) { ReadDepthPng(f, 1000.0); });
  auto rgbs = std::make_shared<std::vector<RgbImage>>(std::vector<RgbImage>{MakeRgb(0), MakeRgb(1)});
  simple("RGB PNG (WritePng)", "preview.png",
         [=](int v, const fs::path& f) { WritePng(f, (*rgbs)[static_cast<size_t>(v)]); },
         [](const fs::path& f) { ReadRgb(f); });
#ifdef VOXFUSE_HAVE_STEREO
  simple("disparity PNG (stereo::WriteDisparityPng)", "disparity.png",
         [=](int v, const fs::path& f) {
           stereo::DisparityImage d((*depths)[static_cast<size_t>(v)].width, (*depths)[static_cast<size_t>(v)].height);
           for (size_t i = 0; i < d.data.size(); ++i) d.data[i] = 10.0f * (*depths)[static_cast<size_t>(v)].data[i];
           stereo::WriteDisparityPng(f, d);
         },
         [](const fs::path& f) { stereo::ReadDisparityPng(f, 256.0); });
#endif

  // Logs and text.
  auto imus = std::make_shared<std::vector<ImuLog>>(std::vector<ImuLog>{MakeImu(0), MakeImu(1)});
  simple("EuRoC IMU CSV (WriteEurocImuCsv)", "data.csv",
         [=](int v, const fs::path& f) { WriteEurocImuCsv(f, (*imus)[static_cast<size_t>(v)]); },
         [](const fs::path& f) { ReadEurocImuCsv(f); });
  simple("JSON / text (WriteFileAtomically: parts.json, IMU models)", "parts.json",
         [](int v, const fs::path& f) { WriteFileAtomically(f, MakeJson(v)); }, nullptr);

  // The reference contents.
  for (const WriterCase& c : cases)
    for (int v = 0; v < 2; ++v) {
      const fs::path dir = refs / Slug(c.name) / std::to_string(v);
      fs::create_directories(dir);
      c.write(v, dir / c.files[0]);
    }
  return cases;
}

WriterCase MapWriter() {
  auto maps = std::make_shared<std::vector<Volume>>();
  maps->push_back(MakeMap(0));
  maps->push_back(MakeMap(1));
  auto fingerprints = std::make_shared<std::vector<std::uint64_t>>(
      std::vector<std::uint64_t>{MapFingerprint((*maps)[0]), MapFingerprint((*maps)[1])});
  return {"map .vdb (SaveVolume)",
          {"map.vdb"},
          [=](int v, const fs::path& f) { SaveVolume((*maps)[static_cast<size_t>(v)], f); },
          [=](const fs::path& f, std::string* why) {
            try {
              const std::uint64_t h = MapFingerprint(LoadVolume(f, UnsealedMaps::kRefuse));
              for (int v = 0; v < 2; ++v)
                if (h == (*fingerprints)[static_cast<size_t>(v)]) return v;
              *why = "loads but holds neither map";
            } catch (const std::exception& e) {
              *why = std::string("unreadable: ") + e.what();
            }
            return -1;
          }};
}

// ---------------------------------------------------------------------------------------------------------------
// The kill loop.

/// Kills per writer: 200 for maps (the bar) and 30 for every other writer, or "MAPS,OTHERS" from the
/// VOXFUSE_CRASH_KILLS variable (the short variant the sanitizer run uses, test/io/CMakeLists.txt).
std::pair<int, int> KillCounts() {
  int maps = 200, others = 30;
  if (const char* env = std::getenv("VOXFUSE_CRASH_KILLS"); env && std::sscanf(env, "%d,%d", &maps, &others) != 2)
    throw Error(std::string("VOXFUSE_CRASH_KILLS must be MAPS,OTHERS, got ") + env);
  return {maps, others};
}

/// Threads of this process. fork() copies only the calling thread, so a lock another thread holds at that moment
/// stays locked forever in the child. OpenVDB's logging library (log4cplus) starts an idle pool when it is loaded,
/// before main; those threads sleep on a condition variable and hold no lock. Worker threads that may be busy are
/// what must not exist: the fixture pins OpenMP and TBB to the calling thread, and every fork checks that the
/// count is still the one at start-up.
int ThreadCount() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("Threads:", 0) == 0) return std::stoi(line.substr(8));
  return -1;
}

bool IsTemporaryName(const std::string& name) { return name.size() > 1 && name[0] == '.' && name.find(".tmp") != std::string::npos; }

size_t CountTemporaries(const fs::path& dir) {
  size_t n = 0;
  for (const auto& entry : fs::directory_iterator(dir)) n += IsTemporaryName(entry.path().filename().string());
  return n;
}

struct KillReport {
  int kills = 0;
  int held[2] = {0, 0};         ///< kills after which the target held content 0 / 1
  int replaced = 0;             ///< kills after which it held the content the killed child was writing
  int mid_write = 0;            ///< kills that left a temporary: the writer died between creating and renaming it
  int saves_completed = 0;      ///< saves the killed children finished (renamed) in all
  size_t max_temporaries = 0;   ///< temporaries present after a kill (stale ones must be cleaned up)
  double save_ms = 0.0;         ///< mean warm-up save of the children (the kill delays cover 1.2 of one)
  std::vector<std::string> failures;
};

/// A forked writer: saves `c` into `file` in a loop, alternating its contents from `first`; it writes 'r' to the
/// pipe when it starts and 's' after every completed save.
struct Child {
  pid_t pid = -1;
  int pipe = -1;
};

Child SpawnWriter(const WriterCase& c, const fs::path& file, int first) {
  int fds[2];
  if (::pipe(fds) != 0) throw Error("pipe failed");
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive a crashed test
    ::close(fds[0]);
    if (::write(fds[1], "r", 1) != 1) ::_exit(4);
    try {
      for (int i = 0;; ++i) {
        c.write((first + i) % 2, file);
        if (::write(fds[1], "s", 1) != 1) ::_exit(4);
      }
    } catch (...) {
      ::_exit(3);
    }
  }
  ::close(fds[1]);
  if (pid < 0) throw Error("fork failed");
  return {pid, fds[0]};
}

/// Reads one byte within timeout_ms; false on timeout or end of stream.
bool ReadByte(int fd, int timeout_ms) {
  pollfd p{fd, POLLIN, 0};
  char byte = 0;
  return ::poll(&p, 1, timeout_ms) == 1 && ::read(fd, &byte, 1) == 1;
}

/// SIGKILLs the child and reaps it; returns its wait status and adds the saves it finished to *saves.
int KillAndReap(Child& child, int* saves) {
  ::kill(child.pid, SIGKILL);
  int status = 0;
  ::waitpid(child.pid, &status, 0);
  char done[256];
  for (ssize_t n; (n = ::read(child.pipe, done, sizeof done)) > 0;) *saves += static_cast<int>(n);
  ::close(child.pipe);
  return status;
}

/// Forks `kills` children that save `c` into `dir` in a loop. Each child first rewrites the content the target
/// holds (a warm-up save, timed: it includes the child's start-up costs, copy-on-write faults of the inherited
/// heap and the folder scan, so it measures this child under the machine's current load), then writes the other
/// content, then the first again, and so on. The child is SIGKILLed after a delay uniform over 1.2 warm-up
/// saves: anywhere in its second save, which replaces one content by the other, or just after it. After each
/// kill every file of the save is checked.
KillReport KillWhileSaving(const WriterCase& c, int kills, std::mt19937& rng, const fs::path& dir,
                           const fs::path& refs, int idle_threads) {
  KillReport report;
  const fs::path target_dir = dir / "target";
  fs::create_directories(target_dir);
  std::uniform_real_distribution<double> fraction(0.0, 1.2);
  // Start from content 0, copied (not written: this process must not have cleaned target_dir already, or its
  // children, which inherit that memory, would skip the cleaning under test).
  const fs::path ref0 = refs / Slug(c.name) / "0";
  for (const std::string& f : c.files) fs::copy_file(ref0 / f, target_dir / f);
  int current = 0;
  double warmup_total_s = 0.0;
  for (int k = 0; k < kills; ++k) {
    const int threads = ThreadCount();
    if (threads != idle_threads) {
      report.failures.push_back("the test process has " + std::to_string(threads) + " threads, " +
                                std::to_string(idle_threads) + " at start-up: a worker pool appeared, fork is unsafe");
      return report;
    }
    Child child = SpawnWriter(c, target_dir / c.files[0], current);
    bool started = ReadByte(child.pipe, 30000);
    const auto start = std::chrono::steady_clock::now();
    started = started && ReadByte(child.pipe, 30000);  // the warm-up save is done
    const double warmup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (started) {
      warmup_total_s += warmup_s;
      std::this_thread::sleep_for(std::chrono::duration<double>(fraction(rng) * warmup_s));
    }
    const int status = KillAndReap(child, &report.saves_completed);
    ++report.kills;
    if (!started || !WIFSIGNALED(status) || WTERMSIG(status) != SIGKILL) {
      report.failures.push_back("kill " + std::to_string(k) + ": the writer did not run until killed (status " +
                                std::to_string(status) + ")");
      continue;
    }
    const size_t temporaries = CountTemporaries(target_dir);
    report.max_temporaries = std::max(report.max_temporaries, temporaries);
    report.mid_write += temporaries > 0;
    int held = -1;
    for (const std::string& f : c.files) {
      std::string why;
      const int v = c.identify(target_dir / f, &why);
      if (v < 0) report.failures.push_back("kill " + std::to_string(k) + ": " + f + ": " + why);
      if (f == c.files[0]) held = v;
    }
    if (held >= 0) {
      ++report.held[held];
      report.replaced += held != current;
      current = held;
    }
  }
  report.save_ms = 1e3 * warmup_total_s / std::max(1, report.kills);
  // The last writer's temporary (if any) is stale now: removed, and nothing else is.
  RemoveStaleTemporaries(target_dir);
  if (CountTemporaries(target_dir) != 0) report.failures.push_back("a stale temporary survived the cleanup");
  for (const std::string& f : c.files)
    if (!fs::exists(target_dir / f)) report.failures.push_back(f + " was removed by the cleanup");
  return report;
}

void PrintRow(const WriterCase& c, const KillReport& r) {
  std::cout << "| " << std::left << std::setw(58) << c.name << std::right << " | " << std::setw(5) << r.kills << " | "
            << std::setw(6) << r.kills - r.replaced << " | " << std::setw(6) << r.replaced << " | " << std::setw(9) << r.mid_write
            << " | " << std::setw(6) << r.saves_completed << " | " << std::setw(7) << std::fixed << std::setprecision(2) << r.save_ms << " | "
            << r.failures.size() << " |\n";
}

class CrashSafeSave : public ::testing::Test {
 protected:
  void SetUp() override {
    omp_set_num_threads(1);  // no OpenMP pool: parallel regions run on the calling thread
    idle_threads_ = ThreadCount();
  }
  int idle_threads_ = 0;
  tbb::global_control one_tbb_thread_{tbb::global_control::max_allowed_parallelism, 1};
  std::mt19937 rng_{20261222};
};

void ExpectSurvived(const WriterCase& c, const KillReport& r) {
  EXPECT_EQ(r.failures.size(), 0u) << c.name << ": first failure: " << (r.failures.empty() ? "" : r.failures[0]);
  EXPECT_LE(r.max_temporaries, 1u) << c.name << ": temporaries of killed writers pile up";
}

TEST_F(CrashSafeSave, MapsSurviveSigkillAtRandomMoments) {
  const fs::path dir = test::ScratchDir("crash_safe_maps_" + std::to_string(::getpid()));
  const WriterCase maps = MapWriter();
  fs::create_directories(dir / "refs" / Slug(maps.name) / "0");
  maps.write(0, dir / "refs" / Slug(maps.name) / "0" / maps.files[0]);
  const KillReport r = KillWhileSaving(maps, KillCounts().first, rng_, dir / "run", dir / "refs", idle_threads_);
  std::cout << "| writer | kills | old kept | new | mid-write | saves done | save ms | failures |\n";
  PrintRow(maps, r);
  EXPECT_EQ(r.kills, KillCounts().first);
  ExpectSurvived(maps, r);
  // Not vacuous: kills landed inside saves (a temporary was left), some after the rename (the new content), and
  // both contents were the survivor.
  EXPECT_GT(r.mid_write, 0);
  EXPECT_GT(r.replaced, 0);
  EXPECT_GT(r.held[0], 0);
  EXPECT_GT(r.held[1], 0);
  fs::remove_all(dir);
}

TEST_F(CrashSafeSave, EveryOtherAtomicWriterSurvivesSigkill) {
  const fs::path dir = test::ScratchDir("crash_safe_writers_" + std::to_string(::getpid()));
  const std::vector<WriterCase> cases = OtherWriters(dir / "refs");
  std::cout << "| writer | kills | old kept | new | mid-write | saves done | save ms | failures |\n";
  int mid_write = 0, kills = 0;
  for (size_t i = 0; i < cases.size(); ++i) {
    const KillReport r =
        KillWhileSaving(cases[i], KillCounts().second, rng_, dir / ("run" + std::to_string(i)), dir / "refs",
                        idle_threads_);
    PrintRow(cases[i], r);
    EXPECT_EQ(r.kills, KillCounts().second);
    ExpectSurvived(cases[i], r);
    mid_write += r.mid_write;
    kills += r.kills;
  }
  std::cout << cases.size() << " writers, " << kills << " kills, " << mid_write << " inside a save\n";
  EXPECT_GT(mid_write, 0);
  fs::remove_all(dir);
}

// The cleanup rule: only files named exactly like WriteAtomically's temporaries, of a writer pid that is no
// live process, go; everything else in the folder stays.
TEST(StaleTemporaries, RemovedOnlyForDeadWriters) {
  const fs::path dir = test::ScratchDir("stale_temporaries_" + std::to_string(::getpid()));
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);  // reaped: its pid names no process now
  const std::string dead = std::to_string(child), self = std::to_string(::getpid());
  const std::string parent = std::to_string(::getppid());
  const std::vector<std::string> stale = {"." + std::string("map.tmp") + dead + "_0.vdb", ".map.tmp" + dead + "_17",
                                          ".x.tmp.tmp" + dead + "_1.tmp", ".a.b.tmp" + dead + "_2.png"};
  const std::vector<std::string> kept = {".map.tmp" + self + "_0.vdb",  // this process: maybe a write in progress
                                         ".map.tmp" + parent + "_0.vdb", ".map.tmp1_0.vdb",  // live processes
                                         "map.tmp" + dead + "_0.vdb",                        // not hidden
                                         ".map.tmp" + dead + ".vdb",                         // no counter
                                         ".map.tmp" + dead + "_0.vdb.bak",                   // not our extension form
                                         ".map.tmpx" + dead + "_0.vdb", "map.vdb", ".hidden"};
  for (const auto& name : stale) test::WriteBytes(dir / name, "partial");
  for (const auto& name : kept) test::WriteBytes(dir / name, "keep");
  fs::create_directories(dir / (".dir.tmp" + dead + "_0"));  // a folder, not a file
  // The first atomic write of this process into the folder cleans it.
  WriteFileAtomically(dir / "out.txt", "new");
  for (const auto& name : stale) EXPECT_FALSE(fs::exists(dir / name)) << name;
  for (const auto& name : kept) EXPECT_TRUE(fs::exists(dir / name)) << name;
  EXPECT_TRUE(fs::is_directory(dir / (".dir.tmp" + dead + "_0")));
  EXPECT_EQ(test::ReadBytes(dir / "out.txt"), "new");
  // Called directly it reports what it removed.
  test::WriteBytes(dir / (".late.tmp" + dead + "_3.txt"), "partial");
  EXPECT_EQ(RemoveStaleTemporaries(dir), 1u);
  EXPECT_EQ(RemoveStaleTemporaries(dir), 0u);
  EXPECT_EQ(RemoveStaleTemporaries(dir / "no_such_folder"), 0u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace voxfuse::io
