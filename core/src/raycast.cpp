#include <voxfuse/core/error.hpp>
#include <voxfuse/core/parallel.hpp>
#include <voxfuse/core/raycast.hpp>

#include <algorithm>
#include <cmath>

namespace voxfuse {
namespace {

/// How far (in the ray's parameter) the ray o + t d (index coordinates) may jump because the tree holds nothing
/// around o: a missing leaf (8^3 voxels) or a missing internal node (128^3, 4096^3) is skipped to its far side.
/// Every point whose floor lies in an empty block samples as unobserved, so the jump cannot pass a hit. 0 when
/// o's leaf exists.
double EmptyBlockExit(const Volume::Grid::ConstAccessor& acc, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const openvdb::Coord ijk(static_cast<int>(std::floor(o.x())), static_cast<int>(std::floor(o.y())),
                           static_cast<int>(std::floor(o.z())));
  // Depth of the node that holds ijk's value: 3 = a leaf, 2 = a tile of a lower internal node (no leaf),
  // 1 = of an upper internal node, 0 or -1 = the root (no upper node).
  const int depth = acc.getValueDepth(ijk);
  if (depth >= 3) return 0.0;
  const int log2dim = depth == 2 ? 3 : depth == 1 ? 7 : 12;
  double t = INFINITY;
  for (int k = 0; k < 3; ++k) {
    const double lo = static_cast<double>((ijk[k] >> log2dim) * (1 << log2dim));  // arithmetic shift: floor
    if (d[k] > 1e-12)
      t = std::min(t, (lo + (1 << log2dim) - o[k]) / d[k]);
    else if (d[k] < -1e-12)
      t = std::min(t, (lo - o[k]) / d[k]);
  }
  return std::isfinite(t) ? t + 1e-6 : 0.0;
}

}  // namespace

RaycastImage Raycast(const Volume& volume, const PinholeCamera& camera, const Pose& T_world_camera,
                     const RaycastConfig& config) {
  Require(camera.width > 0 && camera.height > 0 && camera.width <= 16384 && camera.height <= 16384,
          "Raycast: camera size must be in 1..16384 pixels");
  Require(config.min_depth_m > 0 && config.max_depth_m > config.min_depth_m,
          "Raycast: need 0 < min_depth_m < max_depth_m");
  RaycastImage image;
  image.depth = DepthImage(camera.width, camera.height, 0.0f);
  image.normals_camera.assign(static_cast<size_t>(camera.width) * camera.height, Eigen::Vector3f::Zero());
  if (volume.empty()) return image;

  const double voxel = volume.voxel_size_m(), inv_voxel = 1.0 / voxel;
  const double unknown_step_m = std::max(voxel, 0.5 * volume.truncation_m());
  const Eigen::Matrix3d R = T_world_camera.linear();
  const Eigen::Vector3d origin = T_world_camera.translation();
  const int threads = ThreadCount(config.num_threads);

#pragma omp parallel num_threads(threads)
  {
    SdfSampler sampler(volume);
    auto acc = volume.grid().getConstAccessor();
#pragma omp for schedule(dynamic, 4)
    for (int v = 0; v < camera.height; ++v) {
      for (int u = 0; u < camera.width; ++u) {
        const Eigen::Vector3d dir_camera = camera.RayDirection(u, v);  // z = 1: the ray parameter is z-depth
        const Eigen::Vector3d dir = R * dir_camera;
        const double metres_per_depth = dir.norm();
        const Eigen::Vector3d dir_idx = dir * inv_voxel;
        double z = config.min_depth_m;
        double prev_z = z;
        float prev_sdf = 0.0f;
        bool have_prev_positive = false;
        while (z <= config.max_depth_m) {
          const Eigen::Vector3d p = origin + z * dir;
          const auto s = sampler.Sample(p, config.min_weight);
          if (!s) {
            have_prev_positive = false;
            z += std::max(unknown_step_m / metres_per_depth, EmptyBlockExit(acc, p * inv_voxel, dir_idx));
            continue;
          }
          if (s->sdf_m < 0.0f) {
            if (have_prev_positive) {
              const double hit_z = prev_z + (z - prev_z) * prev_sdf / (prev_sdf - s->sdf_m);
              const auto at_hit = sampler.Sample(origin + hit_z * dir, config.min_weight);
              const Eigen::Vector3f g = at_hit ? at_hit->gradient : s->gradient;
              if (g.norm() > 1e-6f) {
                image.depth(u, v) = static_cast<float>(hit_z);
                image.normals_camera[static_cast<size_t>(v) * camera.width + u] =
                    (R.transpose().cast<float>() * g).normalized();
              }
              break;
            }
            // Entered the band from behind (seen from the other side): keep marching.
            z += 0.5 * voxel / metres_per_depth;
            continue;
          }
          have_prev_positive = true;
          prev_z = z;
          prev_sdf = s->sdf_m;
          const double step_m = std::max(0.5 * voxel, config.step_fraction * s->sdf_m);
          z += step_m / metres_per_depth;
        }
      }
    }
  }
  return image;
}

RgbImage ShadeNormals(const RaycastImage& image) {
  RgbImage rgb(image.depth.width, image.depth.height);
  for (int v = 0; v < rgb.height; ++v) {
    for (int u = 0; u < rgb.width; ++u) {
      if (image.depth(u, v) <= 0.0f) continue;
      const Eigen::Vector3f& n = image.normals_camera[static_cast<size_t>(v) * rgb.width + u];
      // Headlight along the optical axis, a little ambient, a warm grey albedo.
      const float shade = 0.15f + 0.85f * std::max(0.0f, -n.z());
      std::uint8_t* px = rgb.At(u, v);
      px[0] = static_cast<std::uint8_t>(std::min(255.0f, 235.0f * shade));
      px[1] = static_cast<std::uint8_t>(std::min(255.0f, 225.0f * shade));
      px[2] = static_cast<std::uint8_t>(std::min(255.0f, 205.0f * shade));
    }
  }
  return rgb;
}

Pose LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d forward = (target - eye).normalized();
  Eigen::Vector3d right = forward.cross(up);
  if (right.norm() < 1e-6)
    right = forward.cross(Eigen::Vector3d::UnitX().cross(forward).norm() > 1e-6 ? Eigen::Vector3d::UnitX()
                                                                                : Eigen::Vector3d::UnitY());
  right.normalize();
  const Eigen::Vector3d down = forward.cross(right);
  Pose T_world_camera = Pose::Identity();
  T_world_camera.linear().col(0) = right;
  T_world_camera.linear().col(1) = down;
  T_world_camera.linear().col(2) = forward;
  T_world_camera.translation() = eye;
  return T_world_camera;
}

}  // namespace voxfuse
