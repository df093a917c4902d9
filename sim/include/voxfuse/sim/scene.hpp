// Procedural scenes with exact ground truth: signed distance, ray hits and part poses.
#pragma once

#include <voxfuse/core/types.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace voxfuse::sim {

/// A solid shape with a signed distance (positive outside) and an exact ray intersection.
class Shape {
 public:
  virtual ~Shape() = default;
  virtual double SignedDistance(const Eigen::Vector3d& p_world) const = 0;
  /// Smallest t in (t_min, t_max) with origin + t * dir on the surface (dir unit length), or a negative value.
  virtual double Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                           double t_max) const = 0;
  virtual Eigen::AlignedBox3d Bounds() const = 0;
};

/// A named rigid part of a scene with its ground-truth pose (maps part-frame points into the world).
struct ScenePart {
  std::string name;
  Pose T_world_part = Pose::Identity();
};

/// Union of shapes. The world frame has z up.
class Scene {
 public:
  void Add(std::shared_ptr<const Shape> shape);
  /// Signed distance to the union's surface (min over shapes).
  double SignedDistance(const Eigen::Vector3d& p_world) const;
  /// First hit along a unit ray, or a negative value when nothing is hit before t_max.
  double Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_max) const;
  Eigen::AlignedBox3d Bounds() const;

  std::vector<ScenePart> parts;  ///< ground truth of the parts placed in the scene

 private:
  std::vector<std::shared_ptr<const Shape>> shapes_;
  std::vector<Eigen::AlignedBox3d> bounds_;
};

struct EngineSceneConfig {
  double max_part_offset_m = 0.20;    ///< filter triplet placed within +-this of its nominal position, per axis
  double max_part_rotation_deg = 15;  ///< and rotated by at most this about a random axis
  double filter_radius_m = 0.05;      ///< each oil filter is a capped cylinder
  double filter_length_m = 0.14;
};

/// An engine block (ribs, pipes, brackets) on a support frame, with a triplet of equal oil filters hanging
/// below it. The filters' ground truth is parts[0] ("oil_filter_triplet"). The camera grid looks up at the
/// underside, from z below the scene; see EngineViewpoints().
Scene MakeEngineScene(std::uint32_t seed, const EngineSceneConfig& config = {});

/// The filter triplet alone, in its part frame (the frame parts[0].T_world_part refers to).
Scene MakeOilFilterTriplet(const EngineSceneConfig& config = {});

/// A closed room with furniture-like boxes, a sphere and a cylinder; interior viewpoints.
Scene MakeRoomScene(std::uint32_t seed);

struct TerrainSceneConfig {
  double size_m = 40.0;        ///< square extent centred at the origin
  double wall_x_m = 8.0;       ///< a wall along y at this x
  double wall_height_m = 1.0;  ///< its height above the ground
};

/// Rolling slopes, rocks and a wall. TerrainHeight() gives the exact ground height (without rocks/wall).
Scene MakeTerrainScene(std::uint32_t seed, const TerrainSceneConfig& config = {});
/// Height of the terrain surface (the top of rocks and the wall included) at (x, y).
double TerrainHeight(const Scene& terrain, double x, double y);

/// `samples` points on the scene surface visible from the given cameras (for coverage checks).
std::vector<Eigen::Vector3d> SampleVisibleSurface(const Scene& scene, const PinholeCamera& camera,
                                                  const std::vector<Pose>& T_world_cameras, int stride_px,
                                                  double max_range_m);

}  // namespace voxfuse::sim
