// SHOT descriptors (Tombari, Salti, Di Stefano 2010, "Unique signatures of histograms for local surface
// description") with their local reference frames.
#pragma once

#include "voxfuse/core/kdtree.hpp"
#include "voxfuse/core/types.hpp"

#include <Eigen/Core>

#include <array>
#include <vector>

namespace voxfuse::recognition {

constexpr int kShotSize = 352;  ///< 32 volumes (8 azimuth x 2 elevation x 2 radial) x 11 cosine bins
using ShotDescriptor = std::array<float, kShotSize>;

struct ShotConfig {
  /// Spherical support radius R [m] for both the LRF and the histogram; ~10-20x the cloud resolution
  /// (the PCL correspondence-grouping tutorial uses 0.02 on Kinect data).
  double support_radius_m = 0.02;
  int num_threads = 0;  ///< OpenMP threads, 0 = OpenMP default; results do not depend on it
};

struct ShotResult {
  /// Unit Euclidean norm when valid; all NaN when not (as PCL), so invalid ones never match anything.
  std::vector<ShotDescriptor> descriptors;
  /// Local reference frame per keypoint: ROWS are the x, y, z axes in the cloud frame, so
  /// lrfs[i] * (p - keypoint) is p in the LRF. NaN when invalid.
  std::vector<Eigen::Matrix3d> lrfs;
  /// False when the support holds fewer than 5 surface points (or the LRF is degenerate).
  std::vector<bool> valid;
  int num_valid = 0;
};

/// SHOT of each keypoint over the `surface` points within support_radius_m (surface must have normals; points
/// or normals that are non-finite are skipped). Matches PCL 1.13's SHOTEstimation(OMP) with its default
/// SHOTLocalReferenceFrameEstimation at the same radius: LRF from the covariance of (p - keypoint) weighted by
/// (R - |p - keypoint|), x and z signs by the majority of neighbours, y = z x x; the histogram bins the cosine
/// between the LRF z axis and each neighbour's normal, interpolated quadrilinearly (cosine, azimuth, elevation,
/// radius split at R/2).
/// @throw voxfuse::Error if the surface has no normals or support_radius_m <= 0.
ShotResult ComputeShot(const PointCloud& surface, const std::vector<Eigen::Vector3d>& keypoints,
                       const ShotConfig& config);

/// Same, reusing a kd-tree built on exactly `surface.points`.
ShotResult ComputeShot(const PointCloud& surface, const KdTree& surface_tree,
                       const std::vector<Eigen::Vector3d>& keypoints, const ShotConfig& config);

}  // namespace voxfuse::recognition
