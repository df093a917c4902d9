// PCD v0.7 reader and binary writer.
#include <voxfuse/io/point_cloud_io.hpp>

#include <voxfuse/io/atomic_file.hpp>

#include "file_util.hpp"
#include "lzf.hpp"
#include "pose_util.hpp"
#include "scalar_type.hpp"

#include <cmath>
#include <memory>
#include <optional>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using detail::Fail;
using detail::ScalarType;

struct PcdField {
  std::string name;
  ScalarType type;
  int count = 1;
  size_t offset = 0;  ///< byte offset inside one binary record
};

struct PcdHeader {
  std::vector<PcdField> fields;
  size_t point_size = 0;  ///< bytes per binary record
  size_t values_per_point = 0;
  long long width = -1, height = 1, points = -1;
  std::optional<Pose> viewpoint;
  std::string data;
  size_t data_offset = 0;
};

int FieldIndex(const PcdHeader& h, const char* name) {
  for (size_t i = 0; i < h.fields.size(); ++i)
    if (h.fields[i].name == name) return static_cast<int>(i);
  return -1;
}

PcdHeader ParseHeader(const std::string& bytes, const fs::path& file) {
  PcdHeader h;
  detail::LineReader lines(bytes);
  std::string_view line;
  std::vector<std::string_view> sizes, types, counts;
  bool have_fields = false;
  while (lines.Next(line)) {
    const auto trimmed = detail::Trim(line);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    const auto words = detail::SplitWords(trimmed);
    const std::string key(words[0]);
    const std::vector<std::string_view> values(words.begin() + 1, words.end());
    const std::string where = "header line " + std::to_string(lines.line_number()) + " (" + key + ")";
    auto single = [&]() -> long long {
      if (values.size() != 1) Fail(file, where + ": expected one number");
      return detail::ParseOrFail<long long>(values[0], file, where);
    };
    if (key == "VERSION") {
      continue;
    } else if (key == "FIELDS" || key == "COLUMNS") {
      have_fields = true;
      for (auto v : values) h.fields.push_back({std::string(v), {}, 1, 0});
    } else if (key == "SIZE") {
      sizes = values;
    } else if (key == "TYPE") {
      types = values;
    } else if (key == "COUNT") {
      counts = values;
    } else if (key == "WIDTH") {
      h.width = single();
    } else if (key == "HEIGHT") {
      h.height = single();
    } else if (key == "POINTS") {
      h.points = single();
    } else if (key == "VIEWPOINT") {
      if (values.size() != 7) Fail(file, where + ": expected 'tx ty tz qw qx qy qz'");
      double v[7];
      for (int i = 0; i < 7; ++i) v[i] = detail::ParseOrFail<double>(values[i], file, where);
      h.viewpoint = detail::PoseFromTranslationQuaternion(v[0], v[1], v[2], v[4], v[5], v[6], v[3], file, where);
    } else if (key == "DATA") {
      if (values.size() != 1) Fail(file, where + ": expected ascii, binary or binary_compressed");
      h.data = std::string(values[0]);
      h.data_offset = lines.position();
      break;
    } else {
      Fail(file, where + ": unknown PCD header keyword (not a PCD file?)");
    }
  }
  if (h.data.empty()) Fail(file, "bad PCD header: no DATA line (not a PCD file or truncated header)");
  if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
    Fail(file, "unsupported DATA '" + h.data + "' (expected ascii, binary or binary_compressed)");
  if (!have_fields || h.fields.empty()) Fail(file, "bad PCD header: no FIELDS");
  if (sizes.size() != h.fields.size() || types.size() != h.fields.size())
    Fail(file, "bad PCD header: SIZE and TYPE must have one entry per field (" + std::to_string(h.fields.size()) + ")");
  if (!counts.empty() && counts.size() != h.fields.size())
    Fail(file, "bad PCD header: COUNT must have one entry per field");
  for (size_t i = 0; i < h.fields.size(); ++i) {
    PcdField& f = h.fields[i];
    f.type.size = detail::ParseOrFail<int>(sizes[i], file, "SIZE");
    f.type.kind = types[i] == "F" ? ScalarType::kFloat : types[i] == "U" ? ScalarType::kUInt : ScalarType::kInt;
    if ((types[i] != "F" && types[i] != "U" && types[i] != "I") || !f.type.Valid())
      Fail(file, "bad PCD header: field '" + f.name + "' has TYPE " + std::string(types[i]) + " SIZE " +
                     std::string(sizes[i]));
    if (!counts.empty()) f.count = detail::ParseOrFail<int>(counts[i], file, "COUNT");
    if (f.count < 1 || f.count > 100000)
      Fail(file, "bad PCD header: field '" + f.name + "' has COUNT " + std::to_string(f.count));
    f.offset = h.point_size;
    h.point_size += static_cast<size_t>(f.type.size) * f.count;
    h.values_per_point += static_cast<size_t>(f.count);
  }
  if (h.point_size > (1u << 20))
    Fail(file, "bad PCD header: absurd point size " + std::to_string(h.point_size) + " bytes");
  if (h.width < 0 || h.height < 1) Fail(file, "bad PCD header: WIDTH and HEIGHT are required and must be positive");
  constexpr long long kMaxSide = 1LL << 31, kMaxPoints = 1LL << 36;  // far beyond any real scan; avoids overflow
  if (h.width > kMaxSide || h.height > kMaxSide || h.points > kMaxPoints)
    Fail(file, "bad PCD header: absurd WIDTH/HEIGHT/POINTS " + std::to_string(h.width) + "/" +
                   std::to_string(h.height) + "/" + std::to_string(h.points));
  if (h.points < 0) h.points = h.width * h.height;  // POINTS is optional in v0.7
  if (h.points != h.width * h.height)
    Fail(file, "bad PCD header: POINTS " + std::to_string(h.points) + " != WIDTH x HEIGHT " + std::to_string(h.width) +
                   " x " + std::to_string(h.height));
  return h;
}

}  // namespace

PointCloudRead ReadPcd(const fs::path& file) {
  const std::string bytes = detail::ReadFileBytes(file, "PCD file");
  const PcdHeader h = ParseHeader(bytes, file);
  const int fx = FieldIndex(h, "x"), fy = FieldIndex(h, "y"), fz = FieldIndex(h, "z");
  if (fx < 0 || fy < 0 || fz < 0) Fail(file, "PCD has no x y z fields");
  const int fnx = FieldIndex(h, "normal_x"), fny = FieldIndex(h, "normal_y"), fnz = FieldIndex(h, "normal_z");
  const bool has_normals = fnx >= 0 && fny >= 0 && fnz >= 0;
  int frgb = FieldIndex(h, "rgb");
  if (frgb < 0) frgb = FieldIndex(h, "rgba");
  if (frgb >= 0 && h.fields[frgb].type.size != 4) Fail(file, "PCD field rgb/rgba must have SIZE 4");
  const size_t n = static_cast<size_t>(h.points);
  const size_t remaining = bytes.size() - h.data_offset;

  // Accessors for field f (component 0) of point i, one set per DATA kind.
  std::vector<double> ascii;  // values_per_point doubles per point
  std::vector<size_t> ascii_offset(h.fields.size());
  std::unique_ptr<char[]> decompressed;  // structure of arrays (uninitialised: LZF writes every byte)
  const char* records = nullptr;
  std::vector<size_t> soa_offset(h.fields.size());
  if (h.data == "ascii") {
    // Each value needs at least two characters ("0 "): reject absurd counts before allocating.
    if (n * h.values_per_point > remaining / 2 + 1)
      Fail(file, "truncated PCD: " + std::to_string(n) + " points declared but only " + std::to_string(remaining) +
                     " bytes of ascii data");
    for (size_t f = 0, o = 0; f < h.fields.size(); o += h.fields[f].count, ++f) ascii_offset[f] = o;
    ascii.resize(n * h.values_per_point);
    detail::NumberScanner scanner(bytes, h.data_offset);
    for (size_t i = 0; i < ascii.size(); ++i)
      if (!scanner.Next(ascii[i]))
        Fail(file, "truncated or malformed ascii PCD data at point " + std::to_string(i / h.values_per_point) + " of " +
                       std::to_string(n));
  } else if (h.data == "binary") {
    if (remaining < n * h.point_size)
      Fail(file, "truncated PCD: " + std::to_string(n) + " points of " + std::to_string(h.point_size) + " bytes need " +
                     std::to_string(n * h.point_size) + " bytes, file has " + std::to_string(remaining));
    records = bytes.data() + h.data_offset;
  } else {
    if (remaining < 8) Fail(file, "truncated PCD: binary_compressed data has no size words");
    const auto compressed = detail::LoadAt<std::uint32_t>(bytes.data() + h.data_offset);
    const auto uncompressed = detail::LoadAt<std::uint32_t>(bytes.data() + h.data_offset + 4);
    if (uncompressed != n * h.point_size)
      Fail(file, "corrupt PCD: uncompressed size " + std::to_string(uncompressed) + " != " + std::to_string(n) +
                     " points x " + std::to_string(h.point_size) + " bytes");
    if (compressed > remaining - 8)
      Fail(file, "truncated PCD: compressed block of " + std::to_string(compressed) + " bytes, file has " +
                     std::to_string(remaining - 8));
    // LZF expands at most ~88x (264-byte references from 3-byte tokens).
    if (uncompressed > static_cast<std::uint64_t>(compressed) * 100 + 64)
      Fail(file, "corrupt PCD: implausible compression ratio");
    std::string error;
    decompressed.reset(new char[uncompressed]);
    if (!detail::LzfDecompress(bytes.data() + h.data_offset + 8, compressed, decompressed.get(), uncompressed, error))
      Fail(file, "corrupt binary_compressed PCD data: " + error);
    for (size_t f = 0, o = 0; f < h.fields.size(); ++f) {
      soa_offset[f] = o;
      o += n * h.fields[f].type.size * h.fields[f].count;
    }
  }
  auto value = [&](size_t i, int f) -> double {
    const PcdField& field = h.fields[f];
    if (!ascii.empty()) return ascii[i * h.values_per_point + ascii_offset[f]];
    if (records) return detail::LoadScalar(records + i * h.point_size + field.offset, field.type, false);
    return detail::LoadScalar(decompressed.get() + soa_offset[f] + i * field.type.size * field.count, field.type,
                              false);
  };
  auto bits = [&](size_t i, int f) -> std::uint32_t {
    if (!ascii.empty()) {
      const double v = value(i, f);
      if (h.fields[f].type.kind != ScalarType::kFloat) return static_cast<std::uint32_t>(v);
      const float packed = static_cast<float>(v);
      return detail::LoadAt<std::uint32_t>(reinterpret_cast<const char*>(&packed));
    }
    if (records) return detail::LoadBits32(records + i * h.point_size + h.fields[f].offset, false);
    return detail::LoadBits32(decompressed.get() + soa_offset[f] + i * 4 * h.fields[f].count, false);
  };

  PointCloudRead result;
  PointCloudFileInfo& info = result.info;
  info.format = "pcd " + h.data;
  for (const auto& f : h.fields) info.fields.push_back(f.name);
  info.points_in_file = n;
  info.width = static_cast<int>(h.width);
  info.height = static_cast<int>(h.height);
  PointCloud& cloud = result.cloud;
  cloud.T_cloud_sensor = h.viewpoint;
  cloud.points.reserve(n);
  if (has_normals) cloud.normals.reserve(n);
  if (frgb >= 0) cloud.colors.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p(value(i, fx), value(i, fy), value(i, fz));
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    if (has_normals) normal = Eigen::Vector3d(value(i, fnx), value(i, fny), value(i, fnz));
    if (!p.allFinite() || !normal.allFinite()) {
      ++info.dropped_non_finite;
      continue;
    }
    cloud.points.push_back(p);
    if (has_normals) cloud.normals.push_back(normal);
    if (frgb >= 0) cloud.colors.push_back(detail::UnpackRgb(bits(i, frgb)));
  }
  return result;
}

void WritePcd(const fs::path& file, const PointCloud& cloud, const CloudWriteConfig& config) {
  const size_t n = cloud.size();
  if (!cloud.normals.empty() && cloud.normals.size() != n)
    Fail(file, "cloud has " + std::to_string(cloud.normals.size()) + " normals for " + std::to_string(n) + " points");
  if (!cloud.colors.empty() && cloud.colors.size() != n)
    Fail(file, "cloud has " + std::to_string(cloud.colors.size()) + " colours for " + std::to_string(n) + " points");
  const bool normals = !cloud.normals.empty(), colors = !cloud.colors.empty();
  const int coord_size = config.float64_coordinates ? 8 : 4;
  std::string fields = "x y z", size = "", type = "", count = "";
  size = std::to_string(coord_size) + " " + std::to_string(coord_size) + " " + std::to_string(coord_size);
  type = "F F F";
  count = "1 1 1";
  if (normals) fields += " normal_x normal_y normal_z", size += " 4 4 4", type += " F F F", count += " 1 1 1";
  if (colors) fields += " rgb", size += " 4", type += " F", count += " 1";
  const Pose viewpoint = cloud.T_cloud_sensor.value_or(Pose::Identity());
  const Eigen::Quaterniond q(viewpoint.rotation());
  const Eigen::Vector3d t = viewpoint.translation();
  std::string header = "# .PCD v0.7 - Point Cloud Data file format (voxfuse)\nVERSION 0.7\nFIELDS " + fields +
                       "\nSIZE " + size + "\nTYPE " + type + "\nCOUNT " + count + "\nWIDTH " + std::to_string(n) +
                       "\nHEIGHT 1\nVIEWPOINT";
  for (double v : {t.x(), t.y(), t.z(), q.w(), q.x(), q.y(), q.z()}) header += " " + detail::FormatExact(v);
  header += "\nPOINTS " + std::to_string(n) + "\nDATA binary\n";
  detail::ByteWriter out;
  out.Reserve(header.size() + n * (3 * coord_size + (normals ? 12 : 0) + (colors ? 4 : 0)));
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
    if (colors) out.Put(detail::PackRgb(cloud.colors[i]));  // packed bits, declared F like PCL's PointXYZRGB
  }
  WriteFileAtomically(file, out.bytes());
}

}  // namespace voxfuse::io
