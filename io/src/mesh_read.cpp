// Mesh readers: PLY, STL (ascii and binary), OBJ.
#include <voxfuse/io/mesh_io.hpp>

#include "file_util.hpp"
#include "ply_parser.hpp"

#include <array>
#include <cstring>
#include <map>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using detail::Fail;

// Appends the fan (c0, ci, ci+1) of one polygon after validating its indices.
void AddPolygon(TriangleMesh& mesh, const std::vector<long long>& corners, const fs::path& file,
                const std::string& where) {
  if (corners.size() < 3) Fail(file, where + ": face has " + std::to_string(corners.size()) + " corners, need 3");
  const long long n = static_cast<long long>(mesh.vertices.size());
  for (long long c : corners)
    if (c < 0 || c >= n)
      Fail(file, where + ": face index " + std::to_string(c) + " outside the " + std::to_string(n) + " vertices");
  for (size_t i = 1; i + 1 < corners.size(); ++i)
    mesh.triangles.emplace_back(static_cast<int>(corners[0]), static_cast<int>(corners[i]),
                                static_cast<int>(corners[i + 1]));
}

TriangleMesh ReadPlyMesh(const fs::path& file) {
  const std::string bytes = detail::ReadFileBytes(file, "PLY file");
  const detail::PlyHeader header = detail::ParsePlyHeader(bytes, file);
  std::string list_name = "vertex_indices";
  bool has_vertex = false;
  for (const auto& e : header.elements) {
    if (e.name == "vertex") has_vertex = e.Find("x") >= 0 && e.Find("y") >= 0 && e.Find("z") >= 0;
    if (e.name == "face" && e.Find("vertex_indices") < 0 && e.Find("vertex_index") >= 0) list_name = "vertex_index";
  }
  if (!has_vertex) Fail(file, "PLY has no vertex element with x y z");
  const auto data = detail::ReadPlyBody(
      bytes, header, {{"vertex", {"x", "y", "z", "nx", "ny", "nz"}, ""}, {"face", {}, list_name}}, file);
  TriangleMesh mesh;
  const auto& v = data[0].scalars;
  const size_t n = v[0].size();
  mesh.vertices.reserve(n);
  for (size_t i = 0; i < n; ++i) mesh.vertices.emplace_back(v[0][i], v[1][i], v[2][i]);
  if (!v[3].empty() && !v[4].empty() && !v[5].empty())
    for (size_t i = 0; i < n; ++i) mesh.vertex_normals.emplace_back(v[3][i], v[4][i], v[5][i]);
  const auto& faces = data[1];
  std::vector<long long> corners;
  for (size_t f = 0; f + 1 < faces.list_offsets.size(); ++f) {
    corners.clear();
    for (size_t k = faces.list_offsets[f]; k < faces.list_offsets[f + 1]; ++k)
      corners.push_back(static_cast<long long>(faces.list_values[k]));
    AddPolygon(mesh, corners, file, "face " + std::to_string(f));
  }
  return mesh;
}

// Merges bit-identical positions so STL soups become indexed meshes.
class VertexMerger {
 public:
  explicit VertexMerger(TriangleMesh& mesh) : mesh_(mesh) {}
  int Add(float x, float y, float z) {
    std::array<std::uint32_t, 3> key;
    std::memcpy(&key[0], &x, 4), std::memcpy(&key[1], &y, 4), std::memcpy(&key[2], &z, 4);
    const auto [it, inserted] = index_.emplace(key, static_cast<int>(mesh_.vertices.size()));
    if (inserted) mesh_.vertices.emplace_back(x, y, z);
    return it->second;
  }

 private:
  TriangleMesh& mesh_;
  std::map<std::array<std::uint32_t, 3>, int> index_;
};

TriangleMesh ReadStl(const fs::path& file) {
  const std::string bytes = detail::ReadFileBytes(file, "STL file");
  TriangleMesh mesh;
  VertexMerger merger(mesh);
  // ASCII STL starts with "solid" and never contains a NUL byte; binary headers may start with "solid" too.
  const bool ascii = bytes.compare(0, 5, "solid") == 0 && bytes.find('\0') == std::string::npos;
  if (!ascii) {
    if (bytes.size() < 84) Fail(file, "not an STL file (too short for a binary STL header)");
    const size_t n = detail::LoadAt<std::uint32_t>(bytes.data() + 80);
    if (bytes.size() != 84 + 50 * n)
      Fail(file, "binary STL size " + std::to_string(bytes.size()) + " does not match its " + std::to_string(n) +
                     " facets (truncated?)");
    for (size_t f = 0; f < n; ++f) {
      const char* r = bytes.data() + 84 + 50 * f + 12;  // skip the facet normal
      int idx[3];
      for (int c = 0; c < 3; ++c)
        idx[c] = merger.Add(detail::LoadAt<float>(r + 12 * c), detail::LoadAt<float>(r + 12 * c + 4),
                            detail::LoadAt<float>(r + 12 * c + 8));
      mesh.triangles.emplace_back(idx[0], idx[1], idx[2]);
    }
    return mesh;
  }
  detail::LineReader lines(bytes);
  std::string_view line;
  std::vector<int> corners;
  bool in_facet = false;
  while (lines.Next(line)) {
    const auto words = detail::SplitWords(line);
    if (words.empty()) continue;
    const std::string where = "line " + std::to_string(lines.line_number());
    if (words[0] == "facet") {
      in_facet = true;
      corners.clear();
    } else if (words[0] == "vertex") {
      if (!in_facet || words.size() != 4) Fail(file, where + ": malformed vertex line");
      corners.push_back(merger.Add(detail::ParseOrFail<float>(words[1], file, where),
                                   detail::ParseOrFail<float>(words[2], file, where),
                                   detail::ParseOrFail<float>(words[3], file, where)));
    } else if (words[0] == "endfacet") {
      if (corners.size() != 3)
        Fail(file, where + ": facet has " + std::to_string(corners.size()) + " vertices, need 3");
      mesh.triangles.emplace_back(corners[0], corners[1], corners[2]);
      in_facet = false;
    }
  }
  if (in_facet) Fail(file, "truncated ascii STL: last facet has no endfacet");
  return mesh;
}

TriangleMesh ReadObj(const fs::path& file) {
  const std::string text = detail::ReadFileBytes(file, "OBJ file");
  TriangleMesh mesh;
  detail::LineReader lines(text);
  std::string_view line;
  std::vector<long long> corners;
  while (lines.Next(line)) {
    const auto words = detail::SplitWords(line);
    if (words.empty() || words[0].front() == '#') continue;
    const std::string where = "line " + std::to_string(lines.line_number());
    if (words[0] == "v") {
      if (words.size() < 4) Fail(file, where + ": vertex needs x y z");
      mesh.vertices.emplace_back(detail::ParseOrFail<double>(words[1], file, where),
                                 detail::ParseOrFail<double>(words[2], file, where),
                                 detail::ParseOrFail<double>(words[3], file, where));
    } else if (words[0] == "f") {
      corners.clear();
      for (size_t k = 1; k < words.size(); ++k) {
        const auto index = detail::ParseOrFail<long long>(words[k].substr(0, words[k].find('/')), file, where);
        if (index == 0) Fail(file, where + ": OBJ indices start at 1");
        // 1-based; negative counts back from the latest vertex.
        const long long n = static_cast<long long>(mesh.vertices.size());
        const long long corner = index > 0 ? index - 1 : n + index;
        if (corner < 0 || corner >= n)  // named as written in the file, not as the 0-based corner
          Fail(file, where + ": face index " + std::to_string(index) + " outside the " + std::to_string(n) +
                         " vertices defined so far");
        corners.push_back(corner);
      }
      AddPolygon(mesh, corners, file, where);
    }
  }
  return mesh;
}

}  // namespace

TriangleMesh ReadMesh(const fs::path& file) {
  const std::string ext = detail::LowerExtension(file);
  if (ext == "ply") return ReadPlyMesh(file);
  if (ext == "stl") return ReadStl(file);
  if (ext == "obj") return ReadObj(file);
  detail::RequireRegularFile(file, "mesh file");
  Fail(file, "unknown mesh extension '." + ext + "' (expected .ply, .stl or .obj)");
}

}  // namespace voxfuse::io
