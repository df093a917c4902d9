#include <voxfuse/io/las.hpp>

#include "file_util.hpp"
#include "las_header.hpp"

namespace voxfuse::io {

namespace fs = std::filesystem;

LasCloud ReadLas(const fs::path& file, const LasReadConfig& config) {
  LasStreamConfig stream;
  stream.read = config;
  LasPointReader reader(file, stream);
  // The count is checked against the file (LAS) or the chunk table (LAZ) before this allocation.
  const size_t n = static_cast<size_t>(reader.header().point_count);
  LasCloud cloud;
  detail::PrepareLasCloud(reader.header(), n, LasReadConfig{reader.origin()}, cloud);
  std::string records;
  size_t done = 0;
  while (reader.NextRecords(records)) {
    const size_t batch = records.size() / static_cast<size_t>(cloud.header.record_length);
    detail::ConvertLasRecords(records.data(), batch, done, cloud);
    done += batch;
  }
  if (!cloud.colors.empty()) detail::NormaliseLasColours(cloud);
  return cloud;
}

}  // namespace voxfuse::io
