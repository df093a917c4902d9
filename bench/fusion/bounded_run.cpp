// bounded_run: a simulated robot drives a long path through ever new ground (a procedural corridor world: ground
// plane, boxes, poles and boulders on both sides), fusing one lidar scan per frame; every --evict-every frames the
// map forgets the leaves beyond --keep-radius (EvictBeyondRadius). Prints the map's memory (Volume::MemoryBytes)
// and the process's peak RSS at every checkpoint, then the bar: peak memory at the end within 10 % of its value
// at frame 1,000. --keep-radius 0 runs unbounded, for the growth without eviction.
//
//   OMP_WAIT_POLICY=PASSIVE build/bench/fusion/bounded_run --frames 10000 --checkpoint 1000 [--keep-radius 40]
#include <voxfuse/core/error.hpp>
#include <voxfuse/fusion/bounded_map.hpp>
#include <voxfuse/fusion/integrate_scan.hpp>
#include <voxfuse/sim/scene.hpp>
#include <voxfuse/sim/sensors.hpp>
#include <voxfuse/sim/shapes.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <random>
#include <string>

namespace voxfuse::bench {
namespace {

struct Options {
  long frames = 10000;
  long checkpoint = 1000;
  double keep_radius_m = 40.0;  ///< 0 = unbounded
  long evict_every = 10;
  double step_m = 0.4;          ///< path length per frame
  double voxel_m = 0.2;
  int beams = 16;
  int azimuth_steps = 360;
  double range_m = 30.0;
  int threads = 0;
  unsigned seed = 1;
};

/// Lateral offset of the path at distance x along it: a gentle weave, so the heading keeps changing.
double PathY(double x) { return 6.0 * std::sin(x / 60.0); }
double PathHeading(double x) { return std::atan(0.1 * std::cos(x / 60.0)); }

/// Ground (z <= 0) and, every 4 m along the path on both sides, a box, a pole or a boulder 5-12 m off the path,
/// placed only where the path will pass so the scene stays small (a few thousand shapes in a BVH).
sim::Scene CorridorWorld(double length_m, unsigned seed) {
  sim::Scene scene;
  scene.Add(std::make_shared<sim::HalfSpace>(Eigen::Vector3d::UnitZ(), 0.0));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (double x = -50.0; x < length_m + 50.0; x += 4.0)
    for (const double side : {-1.0, 1.0}) {
      const double cx = x + 3.0 * u(rng), cy = PathY(cx) + side * (5.0 + 7.0 * u(rng));
      const double kind = u(rng);
      if (kind < 0.5) {
        Pose T = Pose::Identity();
        T.linear() = Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
        const Eigen::Vector3d half(0.4 + 1.6 * u(rng), 0.4 + 1.6 * u(rng), 0.5 + 2.0 * u(rng));
        T.translation() = Eigen::Vector3d(cx, cy, half.z());
        scene.Add(std::make_shared<sim::Box>(T, half));
      } else if (kind < 0.8) {
        scene.Add(std::make_shared<sim::Cylinder>(Eigen::Vector3d(cx, cy, 0.0),
                                                  Eigen::Vector3d(cx, cy, 3.0 + 4.0 * u(rng)), 0.15 + 0.3 * u(rng)));
      } else {
        const double r = 0.5 + 1.0 * u(rng);
        scene.Add(std::make_shared<sim::Sphere>(Eigen::Vector3d(cx, cy, 0.3 * r), r));
      }
    }
  return scene;
}

Pose SensorPose(double x) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(PathHeading(x), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, PathY(x), 1.8);
  return T;
}

/// VmHWM (peak resident set) and VmRSS of this process [bytes], from /proc/self/status.
std::pair<size_t, size_t> PeakAndCurrentRss() {
  std::ifstream status("/proc/self/status");
  std::string line;
  size_t peak = 0, now = 0;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) peak = std::stoull(line.substr(6)) * 1024;
    if (line.rfind("VmRSS:", 0) == 0) now = std::stoull(line.substr(6)) * 1024;
  }
  return {peak, now};
}

double Mb(size_t bytes) { return static_cast<double>(bytes) / (1024.0 * 1024.0); }

Options Parse(int argc, char** argv) {
  Options o;
  std::map<std::string, std::string> values;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      std::cout << "usage: bounded_run [--frames N] [--checkpoint K] [--keep-radius M (0 = unbounded)]\n"
                   "                   [--evict-every N] [--step M] [--voxel M] [--beams N] [--azimuth N]\n"
                   "                   [--range M] [--threads N] [--seed S]\n";
      std::exit(0);
    }
    if (flag.rfind("--", 0) != 0 || i + 1 >= argc) throw Error("bad argument " + flag + " (see --help)");
    values[flag.substr(2)] = argv[++i];
  }
  auto number = [&](const char* name, double lo, double hi, double fallback) {
    const auto it = values.find(name);
    if (it == values.end()) return fallback;
    char* end = nullptr;
    const double v = std::strtod(it->second.c_str(), &end);
    if (end == it->second.c_str() || *end != '\0' || !(v >= lo && v <= hi))
      throw Error(std::string("--") + name + " must be a number in [" + std::to_string(lo) + ", " +
                  std::to_string(hi) + "], got " + it->second);
    values.erase(it);
    return v;
  };
  o.frames = static_cast<long>(number("frames", 1, 1e7, static_cast<double>(o.frames)));
  o.checkpoint = static_cast<long>(number("checkpoint", 1, 1e7, static_cast<double>(o.checkpoint)));
  o.keep_radius_m = number("keep-radius", 0, 1e5, o.keep_radius_m);
  o.evict_every = static_cast<long>(number("evict-every", 1, 1e6, static_cast<double>(o.evict_every)));
  o.step_m = number("step", 0.01, 10, o.step_m);
  o.voxel_m = number("voxel", 0.01, 10, o.voxel_m);
  o.beams = static_cast<int>(number("beams", 2, 256, o.beams));
  o.azimuth_steps = static_cast<int>(number("azimuth", 8, 8192, o.azimuth_steps));
  o.range_m = number("range", 1, 1000, o.range_m);
  o.threads = static_cast<int>(number("threads", 0, 1024, o.threads));
  o.seed = static_cast<unsigned>(number("seed", 0, 1e9, o.seed));
  if (!values.empty()) throw Error("unknown option --" + values.begin()->first + " (see --help)");
  return o;
}

int Run(const Options& o) {
  const double length = o.step_m * static_cast<double>(o.frames);
  const sim::Scene world = CorridorWorld(length, o.seed);
  sim::LidarConfig lidar;
  lidar.beams = o.beams;
  lidar.azimuth_steps = o.azimuth_steps;
  lidar.min_elevation_deg = -15.0;
  lidar.max_elevation_deg = 15.0;
  lidar.max_range_m = o.range_m;
  lidar.noise_sigma_m = 0.02;
  lidar.seed = o.seed;
  lidar.num_threads = o.threads;
  ScanIntegrationConfig sc;
  sc.max_range_m = o.range_m;
  sc.num_threads = o.threads;
  VolumeConfig vc;
  vc.voxel_size_m = o.voxel_m;
  vc.truncation_m = 3.0 * o.voxel_m;
  Volume volume(vc);
  BoundedMapConfig bounded;
  bounded.radius_m = o.keep_radius_m;
  const bool evict = o.keep_radius_m > 0.0;

  char mode[96] = "unbounded";
  if (evict) std::snprintf(mode, sizeof mode, "keep radius %.1f m every %ld frames", o.keep_radius_m, o.evict_every);
  std::printf("bounded_run: %ld frames, %.2f m/frame (%.0f m path), %s, lidar %d x %d to %.0f m, voxel %.2f m, "
              "%zu scene shapes\n",
              o.frames, o.step_m, length, mode, o.beams, o.azimuth_steps, o.range_m, o.voxel_m, world.size());
  std::printf("| frame | map MB now | map MB peak | leaves | active voxels | evicted leaves | RSS MB | peak RSS MB | s |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  const auto start = std::chrono::steady_clock::now();
  size_t map_peak = 0, map_peak_at_1000 = 0, rss_peak_at_1000 = 0, evicted = 0;
  size_t map_peak_after_1000 = 0;
  for (long f = 1; f <= o.frames; ++f) {
    const Pose T = SensorPose(o.step_m * static_cast<double>(f - 1));
    const PointCloud scan = sim::ScanLidar(world, lidar, T, static_cast<std::uint32_t>(f));
    IntegrateScan(volume, scan, T, sc);
    const bool checkpoint = f % o.checkpoint == 0 || f == o.frames;
    const bool evict_now = evict && f % o.evict_every == 0;
    if (evict_now || checkpoint || f == 1000) {
      const size_t bytes = volume.MemoryBytes();  // the map's high point: right before an eviction
      map_peak = std::max(map_peak, bytes);
      if (f > 1000) map_peak_after_1000 = std::max(map_peak_after_1000, bytes);
    }
    if (evict_now) evicted += EvictBeyondRadius(volume, T.translation(), bounded).leaves_evicted;
    if (f == 1000) {
      map_peak_at_1000 = map_peak;
      rss_peak_at_1000 = PeakAndCurrentRss().first;
    }
    if (checkpoint) {
      const auto [rss_peak, rss] = PeakAndCurrentRss();
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::printf("| %ld | %.2f | %.2f | %zu | %zu | %zu | %.1f | %.1f | %.1f |\n", f, Mb(volume.MemoryBytes()),
                  Mb(map_peak), volume.LeafCount(), volume.ActiveVoxelCount(), evicted, Mb(rss), Mb(rss_peak), s);
      std::fflush(stdout);
    }
  }
  const size_t rss_peak_end = PeakAndCurrentRss().first;
  if (o.frames >= 1000 && map_peak_at_1000 > 0) {
    const double map_ratio = static_cast<double>(std::max(map_peak_after_1000, map_peak_at_1000)) /
                             static_cast<double>(map_peak_at_1000);
    const double rss_ratio = static_cast<double>(rss_peak_end) / static_cast<double>(rss_peak_at_1000);
    const bool pass = map_ratio <= 1.10 && rss_ratio <= 1.10;
    std::printf("peak map memory frames 1000-%ld / up to frame 1000: %.2f / %.2f MB = %.3f\n", o.frames,
                Mb(std::max(map_peak_after_1000, map_peak_at_1000)), Mb(map_peak_at_1000), map_ratio);
    std::printf("peak RSS at frame %ld / at frame 1000: %.1f / %.1f MB = %.3f\n", o.frames, Mb(rss_peak_end),
                Mb(rss_peak_at_1000), rss_ratio);
    std::printf("bar (both within 10 %% of frame 1000): %s\n", pass ? "met" : "NOT met");
  }
  return 0;
}

}  // namespace
}  // namespace voxfuse::bench

int main(int argc, char** argv) {
  try {
    return voxfuse::bench::Run(voxfuse::bench::Parse(argc, argv));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bounded_run: %s\n", e.what());
    return 2;
  }
}
