// Surfaces out of the volume: the zero level set as a mesh or as oriented points.
#pragma once

#include <voxfuse/core/volume.hpp>

namespace voxfuse {

struct MeshConfig {
  float min_weight = 0.0f;  ///< keep triangles whose every vertex lies among voxels observed at least this much
};

/// Zero level set as a triangle mesh (OpenVDB's polygoniser, then triangles touching unobserved space dropped).
/// Vertex normals are the normalised SDF gradient.
TriangleMesh ExtractMesh(const Volume& volume, const MeshConfig& config = {});

struct SurfacePointsConfig {
  float min_weight = 0.0f;  ///< both voxels of a zero crossing must be observed at least this much
  int num_threads = 0;      ///< 0 = OpenMP default
};

/// One point per sign change along the x, y and z edges between observed voxels, placed by linear
/// interpolation, with normal = normalised SDF gradient. Deterministic order (sorted by leaf origin).
PointCloud ExtractSurfacePoints(const Volume& volume, const SurfacePointsConfig& config = {});

}  // namespace voxfuse
