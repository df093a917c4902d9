// Surfaces out of the volume: the zero level set as a mesh or as oriented points.
#pragma once

#include <voxfuse/core/volume.hpp>

#include <vector>

namespace voxfuse {

struct MeshConfig {
  float min_weight = 0.0f;  ///< a cube is meshed only if its 8 voxels are observed at least this much (> 0)
  /// Seams: an edge whose SDF jumps by more than this many truncation distances joins a front band to a back
  /// band (an occlusion boundary), and cubes with such an edge are not meshed. Surfaces seen at grazing angles
  /// change by up to 1 / cos(angle) voxels per voxel, so a bound in voxels (ZeroCrossingConfig's) cuts them.
  float max_jump_truncations = 1.5f;
  int num_threads = 0;  ///< 0 = OpenMP default
};

/// Zero level set as a triangle mesh by marching cubes over every cube of 8 observed voxels: one vertex per zero
/// crossing (shared by the cubes around its edge), triangles facing the positive side (free space). Ambiguous
/// faces separate the negative corners, the same way from both cubes, so the mesh has no cracks where the volume
/// is observed; it stops at unobserved space and at seams. Vertex normals: the normalised SDF gradient, or the
/// mean face normal where the gradient's stencil is not observed. Same mesh for any thread count.
TriangleMesh ExtractMesh(const Volume& volume, const MeshConfig& config = {});

struct ZeroCrossingConfig {
  unsigned axes = 0b111;    ///< bit a set: scan the edges from each voxel to its +x (a = 0), +y (1), +z (2) neighbour
  float min_weight = 0.0f;  ///< both voxels of an edge must be observed at least this much (and with weight > 0)
  /// Edges whose SDF changes by more than this many voxels are seams between a front and a back truncation
  /// band (at occlusion boundaries), not surfaces: a true crossing changes by about one voxel per voxel.
  float max_jump_voxels = 2.0f;
  int num_threads = 0;  ///< 0 = OpenMP default
};

/// A sign change of the SDF on the edge from `voxel` to its +axis neighbour.
struct ZeroCrossing {
  openvdb::Coord voxel;
  int axis = 0;         ///< 0, 1, 2 = x, y, z
  float t = 0.0f;       ///< linear-interpolation position of the zero in [0, 1] from voxel towards the neighbour
  bool rising = false;  ///< sdf < 0 at voxel and >= 0 at the neighbour (the surface faces +axis)
};

/// Every sign change ((a >= 0) != (b >= 0)) on the edges of observed voxels, seams filtered. Deterministic
/// order: by leaf origin, then voxel offset, then axis, whatever the thread count.
std::vector<ZeroCrossing> FindZeroCrossings(const Volume& volume, const ZeroCrossingConfig& config = {});

struct SurfacePointsConfig {
  float min_weight = 0.0f;  ///< both voxels of a zero crossing must be observed at least this much
  int num_threads = 0;      ///< 0 = OpenMP default
};

/// One point per zero crossing (FindZeroCrossings on x, y and z edges), placed by linear interpolation, with
/// normal = normalised SDF gradient; crossings where the gradient cannot be sampled are dropped. Same order.
PointCloud ExtractSurfacePoints(const Volume& volume, const SurfacePointsConfig& config = {});

}  // namespace voxfuse
