// LasPointReader: the records of a LAS or LAZ file batch by batch, bounds-checked, in bounded memory.
#include <voxfuse/io/las.hpp>
#include <voxfuse/io/laz.hpp>

#include "file_util.hpp"
#include "las_header.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace voxfuse::io {

namespace fs = std::filesystem;
using detail::Fail;

struct LasPointReader::Impl {
  fs::path file;
  LasStreamConfig config;
  LasHeaderInfo header;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::optional<LazReader> laz;
  std::ifstream las;  ///< uncompressed: positioned at the next record
  std::uint64_t read = 0, peak = 0, bound = 0;
  std::string records;  ///< Next()'s reused record buffer
  Eigen::Vector3d lo, hi;
  bool check_bounds = false;

  // The first record outside the header bounds fails the file (see LasStreamConfig).
  void CheckBounds(const std::string& bytes) const {
    if (!check_bounds) return;
    const size_t record = static_cast<size_t>(header.record_length), n = bytes.size() / record;
    for (size_t k = 0; k < n; ++k) {
      const char* r = bytes.data() + k * record;
      Eigen::Vector3d p;
      for (int a = 0; a < 3; ++a) p[a] = detail::LoadAt<std::int32_t>(r + 4 * a) * header.scale[a] + header.offset[a];
      if (((p.array() < lo.array()) || (p.array() > hi.array())).any()) {
        std::ostringstream what;
        what.precision(12);
        what << "point " << read + k << " at (" << p.x() << ", " << p.y() << ", " << p.z()
             << ") lies outside the header bounds (" << header.bounds.min().transpose() << ") .. ("
             << header.bounds.max().transpose() << ") by more than a scale step: corrupt point records or a header "
             << "that does not describe them";
        Fail(file, what.str());
      }
    }
  }
};

LasPointReader::LasPointReader(const fs::path& file, const LasStreamConfig& config) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.file = file;
  d.config = config;
  if (config.las_batch_points == 0) Fail(file, "LasStreamConfig.las_batch_points must be >= 1");
  std::uint64_t file_size = 0;
  const std::string head = detail::ReadLasHead(file, file_size);
  const detail::LasLayout layout = detail::ParseLasHeader(head, file_size, file);
  if (layout.compressed) {
    LazReadConfig lc;
    lc.num_threads = config.num_threads;
    lc.chunks_per_batch = config.laz_chunks_per_batch;
    d.laz.emplace(file, lc);  // its chunk table must hold exactly the header's points
    d.header = d.laz->header();
    d.bound = d.laz->chunks_per_batch() * d.laz->largest_chunk_points();
  } else {
    d.header = layout.info;
    const std::uint64_t record = static_cast<std::uint64_t>(d.header.record_length);
    const std::uint64_t available = (file_size - layout.point_offset) / record;
    if (available < d.header.point_count)
      Fail(file, "truncated LAS: header counts " + std::to_string(d.header.point_count) + " points, file holds " +
                     std::to_string(available) + " records");
    d.las.open(file, std::ios::binary);
    if (!d.las) Fail(file, "cannot open LAS file");
    d.las.seekg(static_cast<std::streamoff>(layout.point_offset));
    d.bound = config.las_batch_points;
  }
  const LasHeaderInfo& h = d.header;
  if (config.read.origin)
    d.origin = *config.read.origin;
  else if (h.bounds.min().allFinite() && h.point_count > 0)
    d.origin = h.bounds.min().array().floor().matrix();
  d.check_bounds = h.bounds.min().allFinite() && h.bounds.max().allFinite();
  d.lo = h.bounds.min() - h.scale.cwiseAbs();
  d.hi = h.bounds.max() + h.scale.cwiseAbs();
}

LasPointReader::~LasPointReader() = default;
LasPointReader::LasPointReader(LasPointReader&&) noexcept = default;
LasPointReader& LasPointReader::operator=(LasPointReader&&) noexcept = default;

const LasHeaderInfo& LasPointReader::header() const { return impl_->header; }
const Eigen::Vector3d& LasPointReader::origin() const { return impl_->origin; }
std::uint64_t LasPointReader::points_read() const { return impl_->read; }
std::uint64_t LasPointReader::peak_batch_points() const { return impl_->peak; }
std::uint64_t LasPointReader::batch_point_bound() const { return impl_->bound; }

bool LasPointReader::NextRecords(std::string& records) {
  Impl& d = *impl_;
  const size_t record = static_cast<size_t>(d.header.record_length);
  if (d.laz) {
    if (!d.laz->Next(records)) return false;
  } else {
    records.clear();
    const std::uint64_t n = std::min<std::uint64_t>(d.config.las_batch_points, d.header.point_count - d.read);
    if (n == 0) return false;
    records.resize(static_cast<size_t>(n) * record);
    d.las.read(records.data(), static_cast<std::streamsize>(records.size()));
    if (!d.las) Fail(d.file, "cannot read LAS point records " + std::to_string(d.read) + ".." + std::to_string(d.read + n));
  }
  d.CheckBounds(records);
  const std::uint64_t n = records.size() / record;
  d.read += n;
  d.peak = std::max(d.peak, n);
  return true;
}

bool LasPointReader::Next(LasCloud& batch) {
  Impl& d = *impl_;
  if (!NextRecords(d.records)) {
    detail::PrepareLasCloud(d.header, 0, LasReadConfig{d.origin}, batch);
    return false;
  }
  const size_t n = d.records.size() / static_cast<size_t>(d.header.record_length);
  detail::PrepareLasCloud(d.header, n, LasReadConfig{d.origin}, batch);
  detail::ConvertLasRecords(d.records.data(), n, 0, batch);
  return true;
}

}  // namespace voxfuse::io
