// Triangle meshes on disk: PLY out; PLY, STL and OBJ in.
#pragma once

#include <voxfuse/core/types.hpp>

#include <filesystem>

namespace voxfuse::io {

/// Binary little-endian PLY: vertex float x y z (+ float nx ny nz when the mesh has one normal per vertex),
/// face "list uchar int vertex_indices". Coordinates are narrowed to float. Atomic.
/// @throw voxfuse::Error naming the file when a triangle indexes a missing vertex or the write fails.
void WriteMeshPly(const TriangleMesh& mesh, const std::filesystem::path& file);

}  // namespace voxfuse::io
