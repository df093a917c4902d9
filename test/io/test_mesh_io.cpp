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
    for (const auto& v : mesh.vertices)
      mesh.vertex_normals.push_back((v - Eigen::Vector3d(0.25, 0.25, 0.3)).normalized());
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

TEST(MeshIo, PlyRoundTrip) {
  const auto file = test::ScratchDir("mesh_roundtrip") / "t.ply";
  const TriangleMesh mesh = Tetrahedron(true);
  WriteMeshPly(mesh, file);
  const TriangleMesh back = ReadMesh(file);
  ASSERT_EQ(back.vertices.size(), 4u);
  ASSERT_EQ(back.vertex_normals.size(), 4u);
  EXPECT_EQ(back.triangles, mesh.triangles);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(back.vertices[i], mesh.vertices[i]);                              // small dyadic values: exact in float
    EXPECT_LT((back.vertex_normals[i] - mesh.vertex_normals[i]).norm(), 1e-7);  // float32 rounding
  }
}

TEST(MeshIo, AsciiPlyQuadsCrlfFanTriangulated) {
  const auto file = test::ScratchDir("mesh_ascii") / "q.ply";
  test::WriteBytes(file,
                   "ply\r\nformat ascii 1.0\r\nelement vertex 5\r\nproperty float x\r\nproperty float y\r\n"
                   "property float z\r\nelement face 2\r\nproperty list uchar int vertex_index\r\nend_header\r\n"
                   "0 0 0\r\n1 0 0\r\n1 1 0\r\n0 1 0\r\n0.5 0.5 1\r\n4 0 1 2 3\r\n3 0 1 4\r\n");
  const TriangleMesh mesh = ReadMesh(file);
  ASSERT_EQ(mesh.vertices.size(), 5u);
  ASSERT_EQ(mesh.triangles.size(), 3u);  // quad -> 2 triangles, plus one triangle
  EXPECT_EQ(mesh.triangles[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(mesh.triangles[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(mesh.triangles[2], Eigen::Vector3i(0, 1, 4));
  EXPECT_TRUE(mesh.vertex_normals.empty());
}

std::string BinaryStl(const TriangleMesh& mesh) {
  std::string s(80, ' ');
  s.replace(0, 5, "solid");  // some exporters start binary headers with "solid": size decides
  const auto n = static_cast<std::uint32_t>(mesh.triangles.size());
  s.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : mesh.triangles) {
    float values[12] = {0, 0, 1};
    for (int c = 0; c < 3; ++c)
      for (int a = 0; a < 3; ++a) values[3 + 3 * c + a] = static_cast<float>(mesh.vertices[t[c]][a]);
    s.append(reinterpret_cast<const char*>(values), 48);
    s.append(2, '\0');
  }
  return s;
}

TEST(MeshIo, StlBinaryAndAsciiMergeVertices) {
  const auto dir = test::ScratchDir("mesh_stl");
  const TriangleMesh tet = Tetrahedron(false);
  test::WriteBytes(dir / "b.stl", BinaryStl(tet));
  const TriangleMesh binary = ReadMesh(dir / "b.stl");
  ASSERT_EQ(binary.vertices.size(), 4u);  // 12 facet corners merged to 4 vertices
  ASSERT_EQ(binary.triangles.size(), 4u);
  for (size_t f = 0; f < 4; ++f)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(binary.vertices[binary.triangles[f][c]], tet.vertices[tet.triangles[f][c]]);
  std::string ascii = "solid tet\r\n";
  for (const auto& t : tet.triangles) {
    ascii += "  facet normal 0 0 1\r\n    outer loop\r\n";
    for (int c = 0; c < 3; ++c) {
      const auto& v = tet.vertices[t[c]];
      ascii +=
          "      vertex " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) + "\r\n";
    }
    ascii += "    endloop\r\n  endfacet\r\n";
  }
  ascii += "endsolid tet\r\n";
  test::WriteBytes(dir / "a.stl", ascii);
  const TriangleMesh text = ReadMesh(dir / "a.stl");
  EXPECT_EQ(text.vertices.size(), 4u);
  EXPECT_EQ(text.triangles, binary.triangles);
  const std::string cut = BinaryStl(tet).substr(0, 84 + 50 * 3 + 10);
  test::WriteBytes(dir / "cut.stl", cut);
  ExpectErrorNaming([&] { ReadMesh(dir / "cut.stl"); }, dir / "cut.stl", "does not match");
  test::WriteBytes(dir / "open.stl", ascii.substr(0, ascii.find("endloop")));
  ExpectErrorNaming([&] { ReadMesh(dir / "open.stl"); }, dir / "open.stl", "truncated");
}

TEST(MeshIo, ObjPolygonsSlashesNegativeIndices) {
  const auto dir = test::ScratchDir("mesh_obj");
  test::WriteBytes(dir / "m.obj",
                   "# cube face\nmtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\n"
                   "usemtl a\nf 1/1/1 2/1/1 3/1/1 4/1/1\nv 0.5 0.5 2\nf -5//1 -4//1 -1//1\n");
  const TriangleMesh mesh = ReadMesh(dir / "m.obj");
  ASSERT_EQ(mesh.vertices.size(), 5u);
  ASSERT_EQ(mesh.triangles.size(), 3u);
  EXPECT_EQ(mesh.triangles[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(mesh.triangles[2], Eigen::Vector3i(0, 1, 4));
  test::WriteBytes(dir / "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  ExpectErrorNaming([&] { ReadMesh(dir / "bad.obj"); }, dir / "bad.obj", "line 4");
  ExpectErrorNaming([&] { ReadMesh(dir / "bad.obj"); }, dir / "bad.obj", "face index 9 outside");  // as written
  test::WriteBytes(dir / "two.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n");
  ExpectErrorNaming([&] { ReadMesh(dir / "two.obj"); }, dir / "two.obj", "need 3");
  ExpectErrorNaming([&] { ReadMesh(dir / "none.obj"); }, dir / "none.obj", "no such");
  test::WriteBytes(dir / "m.off", "OFF\n");
  ExpectErrorNaming([&] { ReadMesh(dir / "m.off"); }, dir / "m.off", "extension");
}

}  // namespace
}  // namespace voxfuse::io
