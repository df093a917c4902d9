// Triangle meshes on disk: PLY out; PLY, STL and OBJ in.
#pragma once

#include <voxfuse/core/types.hpp>

#include <filesystem>

namespace voxfuse::io {

/// Binary little-endian PLY: vertex float x y z (+ float nx ny nz when the mesh has one normal per vertex),
/// face "list uchar int vertex_indices". Coordinates are narrowed to float. Atomic.
/// @throw voxfuse::Error naming the file when a triangle indexes a missing vertex or the write fails.
void WriteMeshPly(const TriangleMesh& mesh, const std::filesystem::path& file);

/// Reads a triangle mesh by extension:
/// - .ply (ascii, binary little/big endian, LF or CRLF): vertex x y z (+ nx ny nz), face vertex_indices (or
///   vertex_index) lists; polygons are fan-triangulated.
/// - .stl (ascii "solid ... facet ... vertex" or binary 80-byte header + count + 50-byte facets; binary is chosen
///   when the size matches 84 + 50 * count): bit-identical vertex positions are merged, facet normals dropped.
/// - .obj: "v x y z" and "f a b c ..." (a, a/t, a/t/n, a//n; negative indices relative); polygons fan-triangulated;
///   other statements ignored.
/// Degenerate faces (fewer than 3 corners) are an error; a face index outside the vertex list is an error.
/// @throw voxfuse::Error naming the file and the problem.
TriangleMesh ReadMesh(const std::filesystem::path& file);

}  // namespace voxfuse::io
