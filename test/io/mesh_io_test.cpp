#include <voxfuse/io/mesh_io.hpp>

#include "io_test_util.hpp"
#include "test_data.hpp"

#include <cstring>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using test::ExpectErrorNaming;

TriangleMesh Tetrahedron(bool normals) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1.25}};
  mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  if (normals)
    for (const auto& v : mesh.vertices) mesh.vertex_normals.push_back((v - Eigen::Vector3d(0.25, 0.25, 0.3)).normalized());
  return mesh;
}

TEST(MeshIo, WritePlyBinaryLayout) {
  const auto file = test::ScratchDir("mesh_write") / "t.ply";
  WriteMeshPly(Tetrahedron(true), file);
  const std::string bytes = test::ReadBytes(file);
  const std::string end = "end_header\n";
  const size_t body = bytes.find(end);
  ASSERT_NE(body, std::string::npos);
  const std::string header = bytes.substr(0, body);
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("element vertex 4"), std::string::npos);
  EXPECT_NE(header.find("property float nx"), std::string::npos);
  EXPECT_NE(header.find("element face 4"), std::string::npos);
  // 4 vertices * 6 floats + 4 faces * (1 + 3 * 4) bytes
  ASSERT_EQ(bytes.size() - body - end.size(), 4u * 24u + 4u * 13u);
  const char* data = bytes.data() + body + end.size();
  float z3;
  std::memcpy(&z3, data + 3 * 24 + 8, 4);
  EXPECT_EQ(z3, 1.25f);
  const char* face3 = data + 4 * 24 + 3 * 13;
  EXPECT_EQ(static_cast<unsigned char>(face3[0]), 3u);
  int idx[3];
  std::memcpy(idx, face3 + 1, 12);
  EXPECT_EQ(idx[0], 1);
  EXPECT_EQ(idx[1], 2);
  EXPECT_EQ(idx[2], 3);
}

TEST(MeshIo, WriteRejectsBadIndices) {
  const auto file = test::ScratchDir("mesh_badidx") / "t.ply";
  TriangleMesh mesh = Tetrahedron(false);
  mesh.triangles.push_back({0, 1, 4});
  ExpectErrorNaming([&] { WriteMeshPly(mesh, file); }, file);
  EXPECT_FALSE(fs::exists(file));
}

}  // namespace
}  // namespace voxfuse::io
