// Minimal GeoTIFF reader: uncompressed float32 strips, both byte orders, chunky or planar.
#include <voxfuse/io/geotiff.hpp>

#include <voxfuse/core/error.hpp>

#include <cstring>
#include <fstream>
#include <iterator>
#include <map>

namespace voxfuse::io {
namespace {

class TiffFile {
 public:
  explicit TiffFile(const std::filesystem::path& file) : name_(file.string()) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw Error(name_ + ": cannot open GeoTIFF");
    data_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    Require(data_.size() >= 8, name_ + ": too short for a TIFF file");
    if (data_.compare(0, 2, "II") == 0)
      little_ = true;
    else if (data_.compare(0, 2, "MM") == 0)
      little_ = false;
    else
      throw Error(name_ + ": not a TIFF file (bad byte-order mark)");
    Require(U16(2) == 42, name_ + ": not a classic TIFF (BigTIFF is not supported)");
    const std::uint32_t ifd = U32(4);
    const std::uint16_t n = U16(ifd);
    for (std::uint32_t e = 0; e < n; ++e) {
      const size_t at = ifd + 2 + 12 * static_cast<size_t>(e);
      Tag t{U16(at + 2), U32(at + 4), 0};
      const size_t size = TypeSize(t.type) * static_cast<size_t>(t.count);
      t.offset = size <= 4 ? static_cast<std::uint32_t>(at + 8) : U32(at + 8);
      Check(t.offset, size);
      tags_[U16(at)] = t;
    }
  }

  bool Has(std::uint16_t tag) const { return tags_.count(tag) > 0; }
  std::vector<double> Values(std::uint16_t tag) const {
    auto it = tags_.find(tag);
    if (it == tags_.end()) return {};
    const Tag& t = it->second;
    std::vector<double> v(t.count);
    for (std::uint32_t q = 0; q < t.count; ++q) {
      const size_t at = t.offset + q * TypeSize(t.type);
      switch (t.type) {
        case 1:
        case 2:
        case 7:
          v[q] = static_cast<unsigned char>(data_[at]);
          break;
        case 3:
          v[q] = U16(at);
          break;
        case 4:
          v[q] = U32(at);
          break;
        case 11: {
          const std::uint32_t u = U32(at);
          float f;
          std::memcpy(&f, &u, 4);
          v[q] = f;
          break;
        }
        case 12:
          v[q] = F64(at);
          break;
        default:
          throw Error(name_ + ": unsupported TIFF field type " + std::to_string(t.type));
      }
    }
    return v;
  }
  double Value(std::uint16_t tag, double fallback) const {
    const auto v = Values(tag);
    return v.empty() ? fallback : v[0];
  }
  std::string Text(std::uint16_t tag) const {
    auto it = tags_.find(tag);
    if (it == tags_.end()) return {};
    std::string s = data_.substr(it->second.offset, it->second.count);
    while (!s.empty() && s.back() == '\0') s.pop_back();
    return s;
  }
  float F32(size_t at) const {
    const std::uint32_t u = U32(at);
    float f;
    std::memcpy(&f, &u, 4);
    return f;
  }
  void Check(size_t at, size_t size) const {
    if (at > data_.size() || size > data_.size() - at) throw Error(name_ + ": truncated TIFF (offset beyond the file)");
  }
  const std::string& name() const { return name_; }

 private:
  struct Tag {
    std::uint16_t type;
    std::uint32_t count;
    std::uint32_t offset;
  };
  static size_t TypeSize(std::uint16_t type) {
    switch (type) {
      case 3:
      case 8:
        return 2;
      case 4:
      case 9:
      case 11:
      case 13:
        return 4;
      case 5:
      case 10:
      case 12:
        return 8;
      default:
        return 1;
    }
  }
  std::uint64_t Bytes(size_t at, int n) const {
    Check(at, static_cast<size_t>(n));
    std::uint64_t v = 0;
    for (int b = 0; b < n; ++b) {
      const auto byte = static_cast<std::uint64_t>(static_cast<unsigned char>(data_[at + (little_ ? b : n - 1 - b)]));
      v |= byte << (8 * b);
    }
    return v;
  }
  std::uint16_t U16(size_t at) const { return static_cast<std::uint16_t>(Bytes(at, 2)); }
  std::uint32_t U32(size_t at) const { return static_cast<std::uint32_t>(Bytes(at, 4)); }
  double F64(size_t at) const {
    const std::uint64_t u = Bytes(at, 8);
    double d;
    std::memcpy(&d, &u, 8);
    return d;
  }

  std::string name_;
  std::string data_;
  bool little_ = true;
  std::map<std::uint16_t, Tag> tags_;
};

std::string UnitName(int code) {
  switch (code) {
    case 9002:
      return "ft";
    case 9003:
      return "us-ft";
    default:
      return "m";
  }
}

}  // namespace

GeoRaster ReadGeoTiff(const std::filesystem::path& file) {
  const TiffFile tiff(file);
  const std::string& name = tiff.name();
  GeoRaster r;
  r.width = static_cast<int>(tiff.Value(256, 0));
  r.height = static_cast<int>(tiff.Value(257, 0));
  Require(r.width > 0 && r.height > 0, name + ": TIFF has no image size");
  Require(tiff.Value(259, 1) == 1, name + ": compressed TIFF is not supported (write it uncompressed)");
  Require(!tiff.Has(322), name + ": tiled TIFF is not supported (strips only)");
  const int spp = static_cast<int>(tiff.Value(277, 1));
  Require(spp >= 1 && spp < 64, name + ": bad SamplesPerPixel");
  for (double bits : tiff.Values(258)) Require(bits == 32, name + ": only 32-bit samples are supported");
  for (double format : tiff.Values(339)) Require(format == 3, name + ": only float samples are supported");
  Require(tiff.Has(339), name + ": SampleFormat missing (integer TIFF is not supported)");
  const bool planar = tiff.Value(284, 1) == 2;
  const auto rows_per_strip = static_cast<size_t>(tiff.Value(278, r.height));
  const auto offsets = tiff.Values(273);
  const size_t width = static_cast<size_t>(r.width), height = static_cast<size_t>(r.height);
  const size_t strips_per_band = (height + rows_per_strip - 1) / rows_per_strip;
  Require(offsets.size() == strips_per_band * (planar ? spp : 1), name + ": StripOffsets count does not match");
  r.bands.assign(static_cast<size_t>(spp), std::vector<float>(width * height));
  for (size_t s = 0; s < offsets.size(); ++s) {
    const size_t band = planar ? s / strips_per_band : 0;
    const size_t row0 = (planar ? s % strips_per_band : s) * rows_per_strip;
    const size_t rows = std::min(rows_per_strip, height - row0);
    const size_t samples = rows * width * (planar ? 1 : spp);
    const auto at = static_cast<size_t>(offsets[s]);
    tiff.Check(at, samples * 4);
    for (size_t q = 0; q < samples; ++q) {
      const float v = tiff.F32(at + 4 * q);
      if (planar)
        r.bands[band][row0 * width + q] = v;
      else
        r.bands[q % spp][row0 * width + q / spp] = v;
    }
  }
  const auto scale = tiff.Values(33550);
  const auto tie = tiff.Values(33922);
  if (scale.size() >= 2 && tie.size() >= 6) {
    r.pixel_size_x = scale[0];
    r.pixel_size_y = scale[1];
    r.top_left_x = tie[3] - tie[0] * scale[0];
    r.top_left_y = tie[4] + tie[1] * scale[1];
  }
  if (tiff.Has(42113)) r.nodata = std::stof(tiff.Text(42113));
  const auto keys = tiff.Values(34735);
  for (size_t k = 4; k + 3 < keys.size(); k += 4) {
    if (keys[k] == 3072 && keys[k + 1] == 0) r.epsg = keys[k + 3] == 32767 ? 0 : static_cast<int>(keys[k + 3]);
    if (keys[k] == 3076 && keys[k + 1] == 0) r.linear_unit = UnitName(static_cast<int>(keys[k + 3]));
  }
  std::string citation = tiff.Text(34737);
  if (!citation.empty() && citation.back() == '|') citation.pop_back();
  r.citation = citation;
  return r;
}

std::vector<std::uint16_t> ReadGeoKeys(const std::filesystem::path& file) {
  const TiffFile tiff(file);
  std::vector<std::uint16_t> keys;
  for (double v : tiff.Values(34735)) keys.push_back(static_cast<std::uint16_t>(v));
  return keys;
}

}  // namespace voxfuse::io
