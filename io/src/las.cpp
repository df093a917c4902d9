#include <voxfuse/io/las.hpp>

#include <voxfuse/io/laz.hpp>

#include "file_util.hpp"
#include "las_header.hpp"

namespace voxfuse::io {

namespace fs = std::filesystem;

LasCloud ReadLas(const fs::path& file, const LasReadConfig& config) {
  std::uint64_t file_size = 0;
  const std::string head = detail::ReadLasHead(file, file_size);
  const detail::LasLayout layout = detail::ParseLasHeader(head, file_size, file);
  LasCloud cloud;
  if (layout.compressed) {
    // LAZ: stream the decoded records batch by batch into the cloud.
    LazReader reader(file);
    const size_t n = static_cast<size_t>(reader.header().point_count);
    detail::PrepareLasCloud(reader.header(), n, config, cloud);
    std::string records;
    size_t done = 0;
    while (reader.Next(records)) {
      const size_t batch = records.size() / static_cast<size_t>(cloud.header.record_length);
      detail::ConvertLasRecords(records.data(), batch, done, cloud);
      done += batch;
    }
  } else {
    const std::string bytes = detail::ReadFileBytes(file, "LAS file");
    const LasHeaderInfo& h = layout.info;
    const std::uint64_t available = (bytes.size() - layout.point_offset) / static_cast<std::uint64_t>(h.record_length);
    if (available < h.point_count)
      detail::Fail(file, "truncated LAS: header counts " + std::to_string(h.point_count) + " points, file holds " +
                             std::to_string(available) + " records");
    const size_t n = static_cast<size_t>(h.point_count);
    detail::PrepareLasCloud(h, n, config, cloud);
    detail::ConvertLasRecords(bytes.data() + layout.point_offset, n, 0, cloud);
  }
  if (!cloud.colors.empty()) detail::NormaliseLasColours(cloud);
  return cloud;
}

}  // namespace voxfuse::io
