// PLY point clouds: reader (any PLY with a vertex element) and binary writer.
#include <voxfuse/io/point_cloud_io.hpp>

#include <voxfuse/io/atomic_file.hpp>

#include "file_util.hpp"
#include "ply_parser.hpp"

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using detail::Fail;

float ColorChannel(double value, const detail::ScalarType& type) {
  if (type.kind == detail::ScalarType::kFloat) return static_cast<float>(value);  // already [0, 1]
  const double full = type.size == 1 ? 255.0 : type.size == 2 ? 65535.0 : 255.0;
  return static_cast<float>(value / full);
}

}  // namespace

PointCloudRead ReadPly(const fs::path& file) {
  const std::string bytes = detail::ReadFileBytes(file, "PLY file");
  const detail::PlyHeader header = detail::ParsePlyHeader(bytes, file);
  const detail::PlyElement* vertex = nullptr;
  for (const auto& e : header.elements)
    if (e.name == "vertex") vertex = &e;
  if (!vertex) Fail(file, "PLY has no 'vertex' element");
  for (const char* axis : {"x", "y", "z"})
    if (vertex->Find(axis) < 0) Fail(file, std::string("PLY vertex element has no '") + axis + "' property");
  const detail::PlyRequest request{"vertex", {"x", "y", "z", "nx", "ny", "nz", "red", "green", "blue"}, ""};
  const auto data = detail::ReadPlyBody(bytes, header, {request}, file).front();

  PointCloudRead result;
  result.info.format = header.FormatName();
  for (const auto& p : vertex->properties) result.info.fields.push_back(p.name);
  result.info.points_in_file = vertex->count;
  result.info.width = static_cast<int>(vertex->count);
  const bool normals = !data.scalars[3].empty() && !data.scalars[4].empty() && !data.scalars[5].empty();
  const bool colors = !data.scalars[6].empty() && !data.scalars[7].empty() && !data.scalars[8].empty();
  PointCloud& cloud = result.cloud;
  cloud.points.reserve(vertex->count);
  for (size_t i = 0; i < vertex->count; ++i) {
    const Eigen::Vector3d p(data.scalars[0][i], data.scalars[1][i], data.scalars[2][i]);
    const Eigen::Vector3d n =
        normals ? Eigen::Vector3d(data.scalars[3][i], data.scalars[4][i], data.scalars[5][i]) : Eigen::Vector3d::Zero();
    if (!p.allFinite() || !n.allFinite()) {
      ++result.info.dropped_non_finite;
      continue;
    }
    cloud.points.push_back(p);
    if (normals) cloud.normals.push_back(n);
    if (colors)
      cloud.colors.emplace_back(ColorChannel(data.scalars[6][i], data.scalar_types[6]),
                                ColorChannel(data.scalars[7][i], data.scalar_types[7]),
                                ColorChannel(data.scalars[8][i], data.scalar_types[8]));
  }
  return result;
}

void WritePointCloudPly(const fs::path& file, const PointCloud& cloud, const CloudWriteConfig& config) {
  const size_t n = cloud.size();
  if (!cloud.normals.empty() && cloud.normals.size() != n)
    Fail(file, "cloud has " + std::to_string(cloud.normals.size()) + " normals for " + std::to_string(n) + " points");
  if (!cloud.colors.empty() && cloud.colors.size() != n)
    Fail(file, "cloud has " + std::to_string(cloud.colors.size()) + " colours for " + std::to_string(n) + " points");
  const bool normals = !cloud.normals.empty(), colors = !cloud.colors.empty();
  const std::string coord = config.float64_coordinates ? "double" : "float";
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by voxfuse\nelement vertex " +
                       std::to_string(n) + "\nproperty " + coord + " x\nproperty " + coord + " y\nproperty " + coord +
                       " z\n";
  if (normals) header += "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  header += "end_header\n";
  detail::ByteWriter out;
  out.Reserve(header.size() + n * ((config.float64_coordinates ? 24 : 12) + (normals ? 12 : 0) + (colors ? 3 : 0)));
  out.PutText(header);
  for (size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      if (config.float64_coordinates)
        out.Put(cloud.points[i][a]);
      else
        out.Put(static_cast<float>(cloud.points[i][a]));
    }
    if (normals)
      for (int a = 0; a < 3; ++a) out.Put(static_cast<float>(cloud.normals[i][a]));
    if (colors) {
      const std::uint32_t rgb = detail::PackRgb(cloud.colors[i]);
      out.Put(static_cast<std::uint8_t>(rgb >> 16));
      out.Put(static_cast<std::uint8_t>(rgb >> 8));
      out.Put(static_cast<std::uint8_t>(rgb));
    }
  }
  WriteFileAtomically(file, out.bytes());
}

}  // namespace voxfuse::io
