// Point-to-mesh accuracy of fused maps, for bench/fusion/accuracy.sh (no Python packages needed).
//   mesh_accuracy depth MESH DATA_DIR [STEP]    7-Scenes log: depth_consistency.py's measure. Every STEP-th frame
//       (default 10), every 4th valid pixel (row-major), back-projected with its pose; distance to the mesh both
//       exact (nearest triangle) and as the script measures it (nearest of area/1e-5 uniform surface samples,
//       1e5..4e6). JSON: median, p90, share within COVER_M (env, default 0.02 m).
//   mesh_accuracy kitti MESH LOG_DIR WITHIN_M [MAX_SCANS]   share of the log's scan points (world frame) within
//       WITHIN_M of the mesh (exact), over points in range [0.5, 100] m (what voxfuse integrates) and over all.
//   mesh_accuracy pair-log PAIR_DIR OUT_DIR REPEAT   writes the real lidar pair as a KITTI log, as
//       ../shared/tools/pcd_pair_to_kitti.py does (target at identity, source at relative.txt, alternating).
#include <voxfuse/core/error.hpp>
#include <voxfuse/core/kdtree.hpp>
#include <voxfuse/io/depth_log.hpp>
#include <voxfuse/io/kitti.hpp>
#include <voxfuse/io/mesh_io.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <random>
#include <string>
#include <unordered_map>
#include <vector>

#include "pair_log.hpp"

namespace voxfuse::bench {
namespace {

using Vec3 = Eigen::Vector3d;

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Vec3 ClosestOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Exact point-to-mesh distance: triangles bucketed by the grid cells their bounding boxes overlap; a query visits
// cubic shells of cells around its own until the best distance is below the shell's inner distance.
class MeshDistance {
 public:
  MeshDistance(const TriangleMesh& mesh, double cell) : mesh_(mesh), cell_(cell) {
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      const Eigen::Vector3i& tri = mesh.triangles[t];
      Vec3 lo = mesh.vertices[tri[0]], hi = lo;
      for (int k = 1; k < 3; ++k) lo = lo.cwiseMin(mesh.vertices[tri[k]]), hi = hi.cwiseMax(mesh.vertices[tri[k]]);
      const Eigen::Vector3i a = Cell(lo), b = Cell(hi);
      for (int x = a.x(); x <= b.x(); ++x)
        for (int y = a.y(); y <= b.y(); ++y)
          for (int z = a.z(); z <= b.z(); ++z) cells_[Key({x, y, z})].push_back(static_cast<int>(t));
    }
  }

  /// Distance to the nearest triangle, or max_distance when none lies closer.
  double Distance(const Vec3& p, double max_distance) const {
    const Eigen::Vector3i c = Cell(p);
    double best = max_distance;
    const int rings = static_cast<int>(std::ceil(max_distance / cell_)) + 1;
    for (int k = 0; k <= rings; ++k) {
      for (int x = -k; x <= k; ++x)
        for (int y = -k; y <= k; ++y)
          for (int z = -k; z <= k; ++z) {
            if (std::max({std::abs(x), std::abs(y), std::abs(z)}) != k) continue;
            const auto it = cells_.find(Key({c.x() + x, c.y() + y, c.z() + z}));
            if (it == cells_.end()) continue;
            for (int t : it->second) {
              const Eigen::Vector3i& tri = mesh_.triangles[t];
              const double d =
                  (p - ClosestOnTriangle(p, mesh_.vertices[tri[0]], mesh_.vertices[tri[1]], mesh_.vertices[tri[2]]))
                      .norm();
              best = std::min(best, d);
            }
          }
      if (best <= k * cell_) break;  // every cell not yet visited lies at least k cells away
    }
    return best;
  }

 private:
  Eigen::Vector3i Cell(const Vec3& p) const { return (p / cell_).array().floor().cast<int>(); }
  static long long Key(const Eigen::Vector3i& c) {
    return (static_cast<long long>(c.x() + (1 << 20)) << 42) | (static_cast<long long>(c.y() + (1 << 20)) << 21) |
           static_cast<long long>(c.z() + (1 << 20));
  }
  const TriangleMesh& mesh_;
  double cell_;
  std::unordered_map<long long, std::vector<int>> cells_;
};

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

double Share(const std::vector<double>& v, double limit) {
  return v.empty() ? 0.0
                   : static_cast<double>(std::count_if(v.begin(), v.end(), [&](double d) { return d <= limit; })) /
                         static_cast<double>(v.size());
}

TriangleMesh LoadMesh(const std::string& path) {
  TriangleMesh mesh = io::ReadMesh(path);
  Require(!mesh.triangles.empty(), path + ": mesh has no triangles");
  return mesh;
}

// Uniform surface samples as Open3D's sample_points_uniformly (triangle by area, uniform barycentric), seeded.
std::vector<Vec3> SampleSurface(const TriangleMesh& mesh, size_t n) {
  std::vector<double> cumulative;
  double area = 0.0;
  for (const auto& t : mesh.triangles) {
    area += 0.5 * (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]).norm();
    cumulative.push_back(area);
  }
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> samples(n);
  for (auto& s : samples) {
    const size_t t =
        std::min(mesh.triangles.size() - 1,
                 static_cast<size_t>(std::lower_bound(cumulative.begin(), cumulative.end(), u(rng) * area) -
                                     cumulative.begin()));
    double r1 = std::sqrt(u(rng)), r2 = u(rng);
    const auto& tri = mesh.triangles[t];
    s = (1 - r1) * mesh.vertices[tri[0]] + r1 * (1 - r2) * mesh.vertices[tri[1]] + r1 * r2 * mesh.vertices[tri[2]];
  }
  return samples;
}

double MeshArea(const TriangleMesh& mesh) {
  double area = 0.0;
  for (const auto& t : mesh.triangles)
    area += 0.5 * (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]).norm();
  return area;
}

int Depth(const std::string& mesh_path, const std::string& data, int step) {
  const char* cover_env = std::getenv("COVER_M");
  const double cover = cover_env ? std::atof(cover_env) : 0.02;
  const TriangleMesh mesh = LoadMesh(mesh_path);
  const io::DepthLog log = io::ReadDepthLog(data);
  std::vector<Vec3> points;
  for (size_t f = 0; f < log.frames.size(); f += static_cast<size_t>(step)) {
    Require(log.frames[f].T_world_camera.has_value(), log.frames[f].depth_path + ": frame has no pose");
    const DepthImage depth = io::LoadDepthFrame(log, f);
    const Pose& T = *log.frames[f].T_world_camera;
    size_t valid = 0;
    for (int v = 0; v < depth.height; ++v)
      for (int u = 0; u < depth.width; ++u) {
        const double z = depth(u, v);
        if (!(z > 0) || valid++ % 4 != 0) continue;
        const PinholeCamera& c = log.camera;
        points.push_back(T * Vec3((u - c.cx) / c.fx * z, (v - c.cy) / c.fy * z, z));
      }
  }
  const double cap = 1.0;  // distances beyond 1 m count as 1 m: far above any quantile reported
  const MeshDistance exact_mesh(mesh, 0.05);
  std::vector<double> exact(points.size());
#pragma omp parallel for schedule(dynamic, 1024)
  for (long i = 0; i < static_cast<long>(points.size()); ++i) exact[i] = exact_mesh.Distance(points[i], cap);
  const double area = MeshArea(mesh);
  const size_t n_samples = static_cast<size_t>(std::min(4e6, std::max(1e5, area / 1e-5)));
  const KdTree samples(SampleSurface(mesh, n_samples));
  std::vector<double> sampled(points.size());
#pragma omp parallel for schedule(dynamic, 1024)
  for (long i = 0; i < static_cast<long>(points.size()); ++i) {
    double d2 = 0.0;
    samples.Nearest(points[i], &d2);
    sampled[i] = std::sqrt(d2);
  }
  std::printf(
      "{\"median_m\": %.6f, \"p90_m\": %.6f, \"coverage\": %.6f, \"sampled_median_m\": %.6f, "
      "\"sampled_p90_m\": %.6f, \"sampled_coverage\": %.6f, \"cover_m\": %.4f, \"points\": %zu, "
      "\"mesh_triangles\": %zu, \"surface_samples\": %zu}\n",
      Quantile(exact, 0.5), Quantile(exact, 0.9), Share(exact, cover), Quantile(sampled, 0.5), Quantile(sampled, 0.9),
      Share(sampled, cover), cover, points.size(), mesh.triangles.size(), n_samples);
  return 0;
}

int Kitti(const std::string& mesh_path, const std::string& dir, double within, size_t max_scans) {
  const TriangleMesh mesh = LoadMesh(mesh_path);
  const io::KittiLog log = io::ReadKittiLog(dir);
  Require(log.T_world_velo.size() == log.scan_paths.size(), dir + ": the KITTI log has no poses");
  std::vector<Vec3> points;
  std::vector<char> in_range;
  for (size_t s = 0; s < std::min(max_scans, log.scan_paths.size()); ++s)
    for (const Vec3& p : io::ReadKittiScan(log.scan_paths[s]).points) {
      if (p.squaredNorm() == 0.0) continue;  // vdbfusion_kitti skips these too
      points.push_back(log.T_world_velo[s] * p);
      in_range.push_back(p.norm() >= 0.5 && p.norm() <= 100.0);
    }
  const MeshDistance distance(mesh, std::max(within, 0.02));
  std::vector<char> near(points.size());
#pragma omp parallel for schedule(dynamic, 1024)
  for (long i = 0; i < static_cast<long>(points.size()); ++i)
    near[i] = distance.Distance(points[i], 2.0 * within) <= within;
  size_t n_all = 0, n_range = 0, total_range = 0;
  for (size_t i = 0; i < points.size(); ++i)
    n_all += near[i], n_range += near[i] && in_range[i], total_range += in_range[i];
  std::printf(
      "{\"within_m\": %.4f, \"share_in_range\": %.6f, \"points_in_range\": %zu, \"share_all\": %.6f, "
      "\"points\": %zu, \"mesh_triangles\": %zu}\n",
      within, static_cast<double>(n_range) / std::max<size_t>(1, total_range), total_range,
      static_cast<double>(n_all) / std::max<size_t>(1, points.size()), points.size(), mesh.triangles.size());
  return 0;
}

int Main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "depth" && (argc == 4 || argc == 5)) return Depth(argv[2], argv[3], argc == 5 ? std::stoi(argv[4]) : 10);
  if (mode == "kitti" && (argc == 5 || argc == 6))
    return Kitti(argv[2], argv[3], std::stod(argv[4]), argc == 6 ? std::stoul(argv[5]) : size_t(-1));
  if (mode == "pair-log" && argc == 5) {
    const PairLog log = ReadPairLog(argv[2], std::stoi(argv[4]));
    io::WriteKittiLog(argv[3], log.scans, log.T_world_sensor);
    return 0;
  }
  std::cerr << "usage: mesh_accuracy depth MESH DATA_DIR [STEP]\n"
               "       mesh_accuracy kitti MESH LOG_DIR WITHIN_M [MAX_SCANS]\n"
               "       mesh_accuracy pair-log PAIR_DIR OUT_DIR REPEAT\n";
  return 2;
}

}  // namespace
}  // namespace voxfuse::bench

int main(int argc, char** argv) {
  try {
    return voxfuse::bench::Main(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "mesh_accuracy: " << e.what() << "\n";
    return 1;
  }
}
