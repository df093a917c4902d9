// Rendering the volume from a pinhole camera: depth, normals and a shaded preview.
#pragma once

#include <voxfuse/core/volume.hpp>

namespace voxfuse {

struct RaycastConfig {
  double min_depth_m = 0.1;    ///< rays start this far along the optical axis [m]
  double max_depth_m = 10.0;   ///< and give up beyond [m]
  float min_weight = 0.0f;     ///< voxels observed less than this count as unknown
  double step_fraction = 0.8;  ///< step = step_fraction * |sdf|, at least half a voxel
  int num_threads = 0;         ///< 0 = OpenMP default
};

struct RaycastImage {
  DepthImage depth;                             ///< z-depth in the camera frame [m], 0 = no hit
  std::vector<Eigen::Vector3f> normals_camera;  ///< per pixel, zero where no hit
};

/// Marches each pixel's ray through the SDF and stops at the first + to - crossing.
RaycastImage Raycast(const Volume& volume, const PinholeCamera& camera, const Pose& T_world_camera,
                     const RaycastConfig& config = {});

/// Lambertian shading of the normals with a headlight, background black; for preview PNGs.
RgbImage ShadeNormals(const RaycastImage& image);

/// Camera pose at `eye` looking at `target`, with image "up" as close to `up` as possible.
Pose LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up);

}  // namespace voxfuse
