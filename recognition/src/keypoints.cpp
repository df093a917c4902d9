// Uniform sampling, non-maximum suppression, and the detector dispatch.
#include "voxfuse/recognition/keypoints.hpp"

#include "keypoint_support.hpp"
#include "voxfuse/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace voxfuse::recognition {
namespace detail {

std::vector<int> NonMaxSuppression(const std::vector<Eigen::Vector3d>& points, const KdTree& tree,
                                   const std::vector<double>& response, const std::vector<char>& candidate,
                                   double radius_m, int num_threads) {
  const int n = static_cast<int>(points.size());
  std::vector<char> keep(n, 0);
#pragma omp parallel num_threads(Threads(num_threads))
  {
    std::vector<int> idx;
    std::vector<double> sq;
#pragma omp for schedule(dynamic, 256)
    for (int i = 0; i < n; ++i) {
      if (!candidate[i]) continue;
      if (radius_m <= 0.0) {
        keep[i] = 1;
        continue;
      }
      tree.RadiusSearch(points[i], radius_m, idx, sq);
      bool is_max = true;
      for (int j : idx) {
        if (j == i || !candidate[j]) continue;
        if (response[j] > response[i] || (response[j] == response[i] && j < i)) {
          is_max = false;
          break;
        }
      }
      keep[i] = is_max ? 1 : 0;
    }
  }
  std::vector<int> out;
  for (int i = 0; i < n; ++i)
    if (keep[i]) out.push_back(i);
  return out;
}

}  // namespace detail

std::vector<int> UniformSampling(const PointCloud& cloud, const UniformSamplingConfig& config) {
  Require(config.voxel_size_m > 0.0, "UniformSampling: voxel_size_m must be > 0");
  struct Best {
    double sq_dist;
    int index;
  };
  const double inv = 1.0 / config.voxel_size_m;
  // 21 bits per axis: cells within +-2^20 voxels of the origin.
  auto key = [](const Eigen::Vector3d& cell) {
    auto part = [](double c) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(c) + (1 << 20)) & 0x1FFFFF;
    };
    return (part(cell.x()) << 42) | (part(cell.y()) << 21) | part(cell.z());
  };
  std::unordered_map<std::uint64_t, Best> cells;
  cells.reserve(cloud.points.size() / 4 + 16);
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    const Eigen::Vector3d& p = cloud.points[i];
    if (!p.allFinite()) continue;
    const Eigen::Vector3d cell = (p * inv).array().floor();
    Require((cell.array().abs() < static_cast<double>(1 << 20)).all(),
            "UniformSampling: point too far from the origin for voxel_size_m");
    const double d2 = (p - (cell.array() + 0.5).matrix() * config.voxel_size_m).squaredNorm();
    auto [it, inserted] = cells.try_emplace(key(cell), Best{d2, static_cast<int>(i)});
    if (!inserted && d2 < it->second.sq_dist) it->second = Best{d2, static_cast<int>(i)};  // ties: lower index stays
  }
  std::vector<int> out;
  out.reserve(cells.size());
  for (const auto& [k, best] : cells) out.push_back(best.index);
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<int> DetectKeypoints(const PointCloud& cloud, const KeypointConfig& config) {
  switch (config.method) {
    case KeypointMethod::kUniform:
      return UniformSampling(cloud, config.uniform);
    case KeypointMethod::kIss:
      return Iss(cloud, config.iss);
    case KeypointMethod::kHarris:
      return Harris3D(cloud, config.harris);
    case KeypointMethod::kSift:
      return Sift3D(cloud, config.sift);
  }
  throw Error("DetectKeypoints: unknown keypoint method");
}

KeypointMethod ParseKeypointMethod(const std::string& name) {
  if (name == "uniform") return KeypointMethod::kUniform;
  if (name == "iss") return KeypointMethod::kIss;
  if (name == "harris") return KeypointMethod::kHarris;
  if (name == "sift") return KeypointMethod::kSift;
  throw Error("unknown keypoint method '" + name + "' (expected uniform, iss, harris or sift)");
}

std::string ToString(KeypointMethod method) {
  switch (method) {
    case KeypointMethod::kUniform:
      return "uniform";
    case KeypointMethod::kIss:
      return "iss";
    case KeypointMethod::kHarris:
      return "harris";
    case KeypointMethod::kSift:
      return "sift";
  }
  return "unknown";
}

std::vector<Eigen::Vector3d> Gather(const std::vector<Eigen::Vector3d>& points, const std::vector<int>& indices) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(indices.size());
  for (int i : indices) {
    Require(i >= 0 && static_cast<size_t>(i) < points.size(), "Gather: index out of range");
    out.push_back(points[i]);
  }
  return out;
}

}  // namespace voxfuse::recognition
