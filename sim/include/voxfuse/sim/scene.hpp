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

/// Union of shapes. The world frame has z up. SignedDistance is exact outside every shape and where shapes
/// do not overlap; inside overlapping shapes it is the min of their SDFs. Thread-safe for concurrent queries.
class Scene {
 public:
  void Add(std::shared_ptr<const Shape> shape);
  /// Signed distance to the union's surface (min over shapes).
  double SignedDistance(const Eigen::Vector3d& p_world) const;
  /// First hit t in (0, t_max) along a unit ray (exact up to rounding, 1e-10 m for height fields), or a
  /// negative value when nothing is hit. Shapes whose bounds the ray misses are skipped.
  double Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_max) const;
  /// Union of the shapes' bounds (contains every surface; may be infinite with a HalfSpace).
  Eigen::AlignedBox3d Bounds() const;
  size_t size() const { return shapes_.size(); }

  std::vector<ScenePart> parts;  ///< ground truth of the parts placed in the scene

 private:
  struct Node {  // bounding-volume hierarchy over the bounded shapes, rebuilt by Add()
    Eigen::AlignedBox3d box;
    int left = -1, right = -1;  ///< children (inner node)
    int first = 0, count = 0;   ///< range in order_ (leaf when count > 0)
  };
  void Rebuild();
  int BuildNode(int first, int count);

  std::vector<std::shared_ptr<const Shape>> shapes_;
  std::vector<Eigen::AlignedBox3d> bounds_;
  std::vector<Node> nodes_;
  std::vector<int> order_;      ///< shape indices, leaves' ranges
  std::vector<int> unbounded_;  ///< shapes with infinite bounds (half-spaces), tested for every ray
};

struct EngineSceneConfig {
  /// The filter triplet is placed within +-this of its nominal position, per axis; the vertical offset is then
  /// lowered where needed so that the part at most touches the block's underside (it never goes up into it).
  double max_part_offset_m = 0.20;
  double max_part_rotation_deg = 15;  ///< and rotated by at most this about a uniformly random axis
  double filter_radius_m = 0.05;      ///< each oil filter is a capped cylinder
  double filter_length_m = 0.14;
};

/// An engine block (ribs, pipes, brackets) on a support frame, with a triplet of equal oil filters hanging
/// below it. The filters' ground truth is parts[0] ("oil_filter_triplet"). The camera grid looks up at the
/// underside, from z below the scene; see EngineViewpoints(). Deterministic for a seed.
/// World frame: z up, origin under the block centre; block x in [-0.4, 0.4], y in [-0.25, 0.25],
/// z in [0.6, 1.0] m. @throw voxfuse::Error on an invalid config.
Scene MakeEngineScene(std::uint32_t seed, const EngineSceneConfig& config = {});

/// The filter triplet alone, in its part frame (the frame parts[0].T_world_part refers to): origin at the
/// centre of the mounting plate's top face, z up, the three filters hanging along -z from the plate's
/// underside (z in [-0.012 - filter_length, -0.012]), centres at (x, y) = (-0.12, -0.03), (0, 0.04),
/// (0.14, -0.02); a tab with a bolt on the +x end. parts[0] is {"oil_filter_triplet", identity}.
Scene MakeOilFilterTriplet(const EngineSceneConfig& config = {});

/// The pose MakeEngineScene randomises around (identity rotation, plate 4 cm below the block).
Pose EngineNominalPartPose();

/// A closed room (interior x in [-2, 2], y in [-1.5, 1.5], z in [0, 2.5] m, an InsideOutBox) with
/// furniture-like boxes against the walls and a cylinder pedestal carrying a sphere near the centre; the seed
/// jitters positions and sizes, keeping the RoomViewpoints() loop free.
Scene MakeRoomScene(std::uint32_t seed);

struct TerrainSceneConfig {
  double size_m = 40.0;        ///< square extent centred at the origin
  double wall_x_m = 8.0;       ///< a wall along y at this x
  double wall_height_m = 1.0;  ///< its height above the ground
};

/// Rolling slopes (a HeightField, the first shape, heights within about +-2.5 m of z = 0), seven partly
/// buried rocks (spheres, at least 4 m from the origin and 2.5 m from the wall) and a 0.3 m thick wall (a
/// box along y over 60 % of the extent, centred at y = 0) whose flat top is wall_height_m above the highest
/// ground under it. Deterministic for a seed. @throw voxfuse::Error on an invalid config.
Scene MakeTerrainScene(std::uint32_t seed, const TerrainSceneConfig& config = {});
/// Exact height of the top surface (rocks and the wall included) at (x, y): a vertical ray cast.
/// @throw voxfuse::Error when nothing is below (x, y).
double TerrainHeight(const Scene& terrain, double x, double y);

/// The exact first hits of the rays through every stride_px-th pixel (u, v multiples of stride_px) of each
/// camera, with depth z <= max_range_m, in the world frame (for coverage checks).
std::vector<Eigen::Vector3d> SampleVisibleSurface(const Scene& scene, const PinholeCamera& camera,
                                                  const std::vector<Pose>& T_world_cameras, int stride_px,
                                                  double max_range_m);

}  // namespace voxfuse::sim
