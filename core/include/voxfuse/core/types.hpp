// Plain value types shared by every module: poses, cameras, clouds, images.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <vector>

namespace voxfuse {

/// A rigid transform. Name it after the frames it maps: T_world_camera maps camera points into the world.
using Pose = Eigen::Isometry3d;

/// Ideal pinhole camera in the optical frame (x right, y down, z forward), pixel centres at integer coordinates.
struct PinholeCamera {
  int width = 640;
  int height = 480;
  double fx = 525.0;  ///< focal length [px]
  double fy = 525.0;  ///< focal length [px]
  double cx = 319.5;  ///< principal point [px]
  double cy = 239.5;  ///< principal point [px]

  /// Unit-depth ray direction through pixel (u, v): z component is 1.
  Eigen::Vector3d RayDirection(double u, double v) const { return {(u - cx) / fx, (v - cy) / fy, 1.0}; }
  /// Pixel coordinates of a camera-frame point with z > 0.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_camera) const {
    return {fx * p_camera.x() / p_camera.z() + cx, fy * p_camera.y() / p_camera.z() + cy};
  }
};

/// Row-major single-channel image; depth images hold metres with 0 meaning "no measurement".
template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  std::vector<T> data;

  Image() = default;
  Image(int w, int h, T fill = T{}) : width(w), height(h), data(static_cast<size_t>(w) * h, fill) {}
  T& operator()(int u, int v) { return data[static_cast<size_t>(v) * width + u]; }
  const T& operator()(int u, int v) const { return data[static_cast<size_t>(v) * width + u]; }
  bool empty() const { return data.empty(); }
};

using DepthImage = Image<float>;  ///< metres, 0 = invalid

/// Interleaved 8-bit RGB image.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> data;  ///< width * height * 3, row-major

  RgbImage() = default;
  RgbImage(int w, int h) : width(w), height(h), data(static_cast<size_t>(w) * h * 3, 0) {}
  std::uint8_t* At(int u, int v) { return &data[(static_cast<size_t>(v) * width + u) * 3]; }
  const std::uint8_t* At(int u, int v) const { return &data[(static_cast<size_t>(v) * width + u) * 3]; }
};

/// An unorganised point cloud. `normals` and `colors` are either empty or the same size as `points`.
struct PointCloud {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;
  std::vector<Eigen::Vector3f> colors;  ///< RGB in [0, 1]
  /// Where the sensor was, in the cloud's frame, when known (PCD VIEWPOINT): used to orient normals.
  std::optional<Pose> T_cloud_sensor;

  size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  bool HasNormals() const { return !normals.empty() && normals.size() == points.size(); }
};

/// Indexed triangle mesh.
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<Eigen::Vector3d> vertex_normals;  ///< empty or one per vertex
};

/// Applies a pose to every point (and rotates normals).
PointCloud Transformed(const PointCloud& cloud, const Pose& T_to_from);

}  // namespace voxfuse
