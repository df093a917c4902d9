// Keypoint detectors on point clouds: uniform sampling, ISS, Harris 3D / Tomasi, SIFT 3D (difference of Gaussians).
//
// Every detector returns indices into `cloud.points`, sorted ascending, and is deterministic: the result does
// not depend on num_threads (0 = OpenMP default). Non-finite points are never returned. Lengths in metres.
#pragma once

#include "voxfuse/core/types.hpp"

#include <string>
#include <vector>

namespace voxfuse::recognition {

/// One representative per occupied voxel of a grid anchored at the origin: the point nearest the cell centre
/// (lowest index on ties), as PCL's UniformSampling.
struct UniformSamplingConfig {
  double voxel_size_m = 0.01;  ///< cell edge [m]
};

/// Intrinsic Shape Signatures (Zhong 2009): eigenvalues l1 >= l2 >= l3 of the (radius-weighted, see below)
/// scatter matrix in `salient_radius_m`; keep points with l2/l1 < gamma21 and l3/l2 < gamma32 and at least
/// min_neighbors neighbours, then non-maximum suppression of l3 within `non_max_radius_m`.
struct IssConfig {
  double salient_radius_m = 0.012;  ///< scatter-matrix support [m]; ~6x the cloud resolution
  double non_max_radius_m = 0.008;  ///< suppression radius [m]; ~4x the cloud resolution
  double gamma21 = 0.975;           ///< upper bound of l2 / l1
  double gamma32 = 0.975;           ///< upper bound of l3 / l2
  int min_neighbors = 5;            ///< minimum neighbours in both radii
  bool weighted = true;             ///< weight each neighbour by 1 / (its own neighbour count), as in the paper
  int num_threads = 0;
};

enum class Harris3DResponse {
  kHarris,  ///< det(C) + k * (1 - trace(C)^2) (PCL's offset form; trace(C) = 1 for unit normals)
  kTomasi,  ///< smallest eigenvalue of C (Shi-Tomasi / KLT)
};

/// Harris 3D (Sipiran & Bustos 2011 style, as PCL's HarrisKeypoint3D): C = mean of n n^T over the normals within
/// `radius_m` (requires cloud normals); response per point; keep local maxima within `non_max_radius_m` above
/// `threshold`.
struct Harris3DConfig {
  double radius_m = 0.01;          ///< normal-covariance support [m]
  double non_max_radius_m = 0.01;  ///< suppression radius [m]; 0 disables non-maximum suppression
  Harris3DResponse response = Harris3DResponse::kHarris;
  double k = 0.04;          ///< Harris trace weight
  double threshold = 1e-4;  ///< minimum response (unitless; an ideal 3-plane corner gives 1/27 Harris, 1/3 Tomasi)
  int min_neighbors = 5;    ///< points with fewer neighbours get no response
  int num_threads = 0;
};

enum class Sift3DSignal {
  kCurvature,  ///< surface variation from PCA in `signal_radius_m`
  kZ,          ///< the z coordinate (height maps, terrain)
  kLuminance,  ///< mean of the RGB colours (requires cloud colors)
};

/// SIFT 3D (Lowe's DoG on a per-point scalar, after PCL's SIFTKeypoint): per octave o the cloud is subsampled to
/// spacing h_o = min_scale_m * 2^o (greedily in index order, so a rigid motion of the cloud gives the same samples);
/// the scalar is Gaussian-smoothed at sigma_s = h_o * 2^(s / scales_per_octave) for s = -1 .. scales_per_octave + 1
/// (weights over the samples within 3 sigma_s); a sample is a keypoint where a difference of adjacent smoothings is
/// a strict extremum over the samples within 2 h_o in this and the adjacent scales, with |DoG| >= min_contrast.
/// The keypoint is the input point within h_o of that sample where the DoG is most extreme.
struct Sift3DConfig {
  double min_scale_m = 0.005;  ///< finest sample spacing and scale [m]; ~3x the cloud resolution
  int num_octaves = 3;
  int scales_per_octave = 4;
  double min_contrast = 1e-3;  ///< minimum |DoG| in signal units
  Sift3DSignal signal = Sift3DSignal::kCurvature;
  double signal_radius_m = 0.01;  ///< PCA radius for kCurvature [m]
  int num_threads = 0;
};

/// @throw voxfuse::Error on a non-positive size/radius, or (Harris) a cloud without normals, or (SIFT
/// kLuminance) a cloud without colors.
std::vector<int> UniformSampling(const PointCloud& cloud, const UniformSamplingConfig& config);
std::vector<int> Iss(const PointCloud& cloud, const IssConfig& config);
std::vector<int> Harris3D(const PointCloud& cloud, const Harris3DConfig& config);
std::vector<int> Sift3D(const PointCloud& cloud, const Sift3DConfig& config);

enum class KeypointMethod { kUniform, kIss, kHarris, kSift };

/// All detectors' settings plus which one to run (for the pipeline and the CLI).
struct KeypointConfig {
  KeypointMethod method = KeypointMethod::kUniform;
  UniformSamplingConfig uniform;
  IssConfig iss;
  Harris3DConfig harris;
  Sift3DConfig sift;
};

/// Runs the selected detector.
std::vector<int> DetectKeypoints(const PointCloud& cloud, const KeypointConfig& config);

/// "uniform", "iss", "harris", "sift" (the CLI's --keypoints values). @throw voxfuse::Error on another name.
KeypointMethod ParseKeypointMethod(const std::string& name);
std::string ToString(KeypointMethod method);

/// Points at the given indices (convenience for descriptor computation).
std::vector<Eigen::Vector3d> Gather(const std::vector<Eigen::Vector3d>& points, const std::vector<int>& indices);

}  // namespace voxfuse::recognition
