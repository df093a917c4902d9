// LAS output: a fresh LAS 1.2 file from a point cloud, and the uncompressed copy of a LAS/LAZ file.
#include <voxfuse/io/atomic_file.hpp>
#include <voxfuse/io/las.hpp>
#include <voxfuse/io/laz.hpp>

#include "file_util.hpp"
#include "las_header.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

namespace voxfuse::io {

namespace fs = std::filesystem;
using detail::Fail;
using detail::LoadAt;

namespace {

template <typename T>
void StoreAt(std::string& bytes, size_t at, T value) {
  std::memcpy(&bytes[at], &value, sizeof(T));
}

void WriteOrFail(std::ofstream& out, const std::string& bytes, const fs::path& file) {
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) Fail(file, "cannot write LAS file");
}

}  // namespace

void WriteLas(const fs::path& file, const PointCloud& cloud, const LasWriteConfig& config) {
  if (!(config.scale.array() > 0.0).all() || !config.scale.allFinite())
    Fail(file, "LAS scale factors must be positive and finite");
  Eigen::AlignedBox3d box;
  for (const auto& p : cloud.points) {
    if (!p.allFinite()) Fail(file, "cannot write a non-finite point to LAS");
    box.extend(p);
  }
  const size_t n = cloud.size();
  if (n > std::numeric_limits<std::uint32_t>::max()) Fail(file, "more points than LAS 1.2 can count");
  const bool rgb = !cloud.colors.empty();
  if (rgb && cloud.colors.size() != n) Fail(file, "colour count differs from the point count");
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  if (config.offset)
    offset = *config.offset;
  else if (n > 0)
    offset = box.min().array().floor().matrix();
  const int format = rgb ? 2 : 0;
  const int record = rgb ? 26 : 20;

  std::string bytes(227 + n * record, '\0');
  std::memcpy(&bytes[0], "LASF", 4);
  bytes[24] = 1;
  bytes[25] = 2;
  std::memcpy(&bytes[26], "voxfuse", 7);
  std::memcpy(&bytes[58], "voxfuse", 7);
  StoreAt<std::uint16_t>(bytes, 94, 227);
  StoreAt<std::uint32_t>(bytes, 96, 227);
  bytes[104] = static_cast<char>(format);
  StoreAt<std::uint16_t>(bytes, 105, static_cast<std::uint16_t>(record));
  StoreAt<std::uint32_t>(bytes, 107, static_cast<std::uint32_t>(n));
  StoreAt<std::uint32_t>(bytes, 111, static_cast<std::uint32_t>(n));  // all first (single) returns
  Eigen::AlignedBox3d stored;
  for (size_t i = 0; i < n; ++i) {
    const size_t at = 227 + i * record;
    Eigen::Vector3d back;
    for (int a = 0; a < 3; ++a) {
      const double q = std::round((cloud.points[i][a] - offset[a]) / config.scale[a]);
      if (!(q >= std::numeric_limits<std::int32_t>::min() && q <= std::numeric_limits<std::int32_t>::max()))
        Fail(file, "point " + std::to_string(i) + " does not fit LAS int32 coordinates at scale " +
                       std::to_string(config.scale[a]) + " (choose a coarser scale)");
      StoreAt<std::int32_t>(bytes, at + 4 * a, static_cast<std::int32_t>(q));
      back[a] = q * config.scale[a] + offset[a];
    }
    stored.extend(back);
    bytes[at + 14] = 0x09;  // return 1 of 1
    if (rgb) {
      for (int c = 0; c < 3; ++c) {
        const float v = std::clamp(cloud.colors[i][c], 0.0f, 1.0f);
        StoreAt<std::uint16_t>(bytes, at + 20 + 2 * c, static_cast<std::uint16_t>(std::lround(v * 65535.0f)));
      }
    }
  }
  for (int a = 0; a < 3; ++a) {
    StoreAt<double>(bytes, 131 + 8 * a, config.scale[a]);
    StoreAt<double>(bytes, 155 + 8 * a, offset[a]);
    // Bounds of the stored (quantised) coordinates, so readers' bounds checks hold exactly.
    StoreAt<double>(bytes, 179 + 16 * a, n ? stored.max()[a] : 0.0);
    StoreAt<double>(bytes, 187 + 16 * a, n ? stored.min()[a] : 0.0);
  }
  WriteFileAtomically(file, bytes);
}

void WriteLasRecordsOf(const fs::path& input, const fs::path& output) {
  std::uint64_t file_size = 0;
  const std::string head = detail::ReadLasHead(input, file_size);
  const detail::LasLayout layout = detail::ParseLasHeader(head, file_size, input);
  const LasHeaderInfo& h = layout.info;

  // Header and VLRs as they are, less the LASzip VLR that describes the compression.
  std::string out_head = head.substr(0, layout.header_size);
  std::uint32_t vlrs = 0;
  for (size_t v = 0, at = layout.header_size; v < layout.vlr_count && at + 54 <= layout.point_offset; ++v) {
    const size_t length = LoadAt<std::uint16_t>(head.data() + at + 20);
    if (at + 54 + length > layout.point_offset)
      Fail(input, "bad LAS: VLR " + std::to_string(v) + " runs past the point data");
    const bool laszip = std::strncmp(head.data() + at + 2, "laszip encoded", 16) == 0;
    if (!laszip) {
      out_head.append(head, at, 54 + length);
      ++vlrs;
    }
    at += 54 + length;
  }
  const size_t point_offset = out_head.size();
  StoreAt<std::uint32_t>(out_head, 96, static_cast<std::uint32_t>(point_offset));
  StoreAt<std::uint32_t>(out_head, 100, vlrs);
  out_head[104] = static_cast<char>(h.point_format);
  const std::uint64_t record = static_cast<std::uint64_t>(h.record_length);

  // 1.4 EVLRs follow the points (after LAZ's chunk table); they are copied and their offset moved.
  std::string evlrs;
  if (h.version_minor >= 4) {
    const auto evlr_start = LoadAt<std::uint64_t>(head.data() + 235);
    const auto evlr_count = LoadAt<std::uint32_t>(head.data() + 243);
    if (evlr_count > 0) {
      if (evlr_start < layout.point_offset || evlr_start > file_size)
        Fail(input, "bad LAS: EVLR offset outside the file");
      std::ifstream in(input, std::ios::binary);
      evlrs.resize(static_cast<size_t>(file_size - evlr_start));
      in.seekg(static_cast<std::streamoff>(evlr_start));
      in.read(evlrs.data(), static_cast<std::streamsize>(evlrs.size()));
      if (!in) Fail(input, "cannot read the EVLRs");
      size_t end = 0;
      for (std::uint32_t e = 0; e < evlr_count; ++e) {
        if (end + 60 > evlrs.size()) Fail(input, "bad LAS: EVLR " + std::to_string(e) + " runs past the file");
        end += 60 + static_cast<size_t>(LoadAt<std::uint64_t>(evlrs.data() + end + 20));
        if (end > evlrs.size()) Fail(input, "bad LAS: EVLR " + std::to_string(e) + " runs past the file");
      }
      evlrs.resize(end);
      StoreAt<std::uint64_t>(out_head, 235, point_offset + h.point_count * record);
    }
  }

  WriteAtomically(output, [&](const fs::path& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    if (!out) Fail(output, "cannot create LAS file");
    WriteOrFail(out, out_head, output);
    LasPointReader reader(input);  // LAS or LAZ, batch by batch, bounds-checked
    std::string records;
    while (reader.NextRecords(records)) WriteOrFail(out, records, output);
    WriteOrFail(out, evlrs, output);
    out.close();
    if (!out) Fail(output, "cannot write LAS file");
  });
}

}  // namespace voxfuse::io
