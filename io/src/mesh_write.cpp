#include <voxfuse/io/mesh_io.hpp>

#include <voxfuse/io/atomic_file.hpp>

#include "file_util.hpp"

#include <string>

namespace voxfuse::io {

void WriteMeshPly(const TriangleMesh& mesh, const std::filesystem::path& file) {
  const bool with_normals = !mesh.vertex_normals.empty();
  if (with_normals && mesh.vertex_normals.size() != mesh.vertices.size())
    detail::Fail(file, "mesh has " + std::to_string(mesh.vertex_normals.size()) + " normals for " +
                           std::to_string(mesh.vertices.size()) + " vertices");
  const int n = static_cast<int>(mesh.vertices.size());
  for (const auto& t : mesh.triangles)
    if ((t.array() < 0).any() || (t.array() >= n).any())
      detail::Fail(file, "triangle indexes vertex beyond the " + std::to_string(n) + " vertices");

  detail::ByteWriter out;
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by voxfuse\n";
  header += "element vertex " + std::to_string(mesh.vertices.size()) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  if (with_normals) header += "property float nx\nproperty float ny\nproperty float nz\n";
  header += "element face " + std::to_string(mesh.triangles.size()) + "\n";
  header += "property list uchar int vertex_indices\nend_header\n";
  out.Reserve(header.size() + mesh.vertices.size() * (with_normals ? 24 : 12) + mesh.triangles.size() * 13);
  out.PutText(header);
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    for (int a = 0; a < 3; ++a) out.Put(static_cast<float>(mesh.vertices[i][a]));
    if (with_normals)
      for (int a = 0; a < 3; ++a) out.Put(static_cast<float>(mesh.vertex_normals[i][a]));
  }
  for (const auto& t : mesh.triangles) {
    out.Put(static_cast<std::uint8_t>(3));
    for (int a = 0; a < 3; ++a) out.Put(static_cast<std::int32_t>(t[a]));
  }
  WriteFileAtomically(file, out.bytes());
}

}  // namespace voxfuse::io
