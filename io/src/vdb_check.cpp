#include "vdb_check.hpp"

#include "file_util.hpp"

#include <array>
#include <cstring>
#include <fstream>
#include <optional>
#include <vector>

namespace voxfuse::io::detail {
namespace {

constexpr std::int64_t kVdbMagic = 0x56444220;    // "VDB " as OpenVDB writes it (little-endian int64)
constexpr std::uint32_t kOldestVersion = 222;     // per-grid compression flags (OpenVDB 3.0, 2013)
constexpr std::uint32_t kInstancingVersion = 217;  // grid descriptors name an instance parent from here on
constexpr std::int32_t kMaxEntries = 1 << 20;      // metadata fields or grids: far beyond any real file

// Slice-by-8 tables of the reflected polynomial 0xEDB88320.
const std::array<std::array<std::uint32_t, 256>, 8>& CrcTables() {
  static const auto tables = [] {
    std::array<std::array<std::uint32_t, 256>, 8> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[0][i] = c;
    }
    for (std::uint32_t i = 0; i < 256; ++i)
      for (int s = 1; s < 8; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFF];
    return t;
  }();
  return tables;
}

// Reads the structure with every length checked against the bytes left. Positions are file offsets.
class Cursor {
 public:
  Cursor(std::ifstream& in, std::int64_t size, const fs::path& file) : in_(in), size_(size), file_(file) {}

  std::int64_t pos() const { return pos_; }
  std::int64_t left() const { return size_ - pos_; }

  void Seek(std::int64_t pos, const char* what) {
    if (pos < 0 || pos > size_)
      Fail(file_, std::string("corrupt VDB file: ") + what + " at byte " + std::to_string(pos) + " beyond its " +
                      std::to_string(size_) + " bytes");
    in_.seekg(pos);
    pos_ = pos;
  }
  void Read(void* out, std::int64_t n, const char* what) {
    if (n < 0 || n > left())
      Fail(file_, std::string("corrupt or truncated VDB file: ") + what + " needs " + std::to_string(n) +
                      " bytes at byte " + std::to_string(pos_) + ", " + std::to_string(left()) + " left");
    in_.read(static_cast<char*>(out), n);
    if (!in_) Fail(file_, std::string("cannot read VDB file (") + what + ")");
    pos_ += n;
  }
  template <typename T>
  T Get(const char* what) {
    T v;
    Read(&v, sizeof(T), what);
    return v;
  }
  std::string String(const char* what) {
    const auto n = Get<std::uint32_t>(what);
    std::string s(std::min<std::int64_t>(n, left() + 1), '\0');
    Read(s.data(), n, what);
    return s;
  }
  std::int32_t Count(const char* what) {
    const auto n = Get<std::int32_t>(what);
    if (n < 0 || n > kMaxEntries)
      Fail(file_, std::string("corrupt VDB file: ") + what + " " + std::to_string(n) + " at byte " +
                      std::to_string(pos_ - 4));
    return n;
  }
  void Skip(std::int64_t n, const char* what) {
    if (n < 0 || n > left())
      Fail(file_, std::string("corrupt or truncated VDB file: ") + what + " of " + std::to_string(n) +
                      " bytes at byte " + std::to_string(pos_) + ", " + std::to_string(left()) + " left");
    Seek(pos_ + n, what);
  }

 private:
  std::ifstream& in_;
  std::int64_t size_;
  std::int64_t pos_ = 0;
  const fs::path& file_;
};

// A metadata map (file or grid level): count, then name, type name, value size and value per field. Returns the
// offset of the checksum field's value when `checksum` is asked for and present.
std::optional<std::int64_t> CheckMetadata(Cursor& c, const fs::path& file, bool checksum) {
  std::optional<std::int64_t> at;
  const auto count = c.Count("metadata count");
  for (std::int32_t i = 0; i < count; ++i) {
    const std::string name = c.String("metadata name");
    const std::string type = c.String("metadata type name");
    const auto size = c.Get<std::uint32_t>("metadata value size");
    if (checksum && name == kVdbChecksumField) {
      if (type != "int64" || size != 8) Fail(file, std::string("corrupt VDB file: '") + kVdbChecksumField + "' is not an int64");
      at = c.pos();
    }
    c.Skip(size, "metadata value");
  }
  return at;
}

void CheckCrc(std::ifstream& in, std::int64_t size, std::int64_t field, const fs::path& file) {
  in.clear();
  in.seekg(0);
  std::vector<char> buffer(1 << 20);
  std::uint32_t crc = 0;
  std::uint64_t stored = 0;
  for (std::int64_t pos = 0; pos < size;) {
    const auto n = static_cast<std::size_t>(std::min<std::int64_t>(buffer.size(), size - pos));
    in.read(buffer.data(), static_cast<std::streamsize>(n));
    if (!in) Fail(file, "cannot read VDB file for its checksum");
    // The field's own bytes count as zero (that is how the writer computed it).
    for (std::int64_t b = std::max(pos, field); b < std::min<std::int64_t>(pos + n, field + 8); ++b) {
      stored |= static_cast<std::uint64_t>(static_cast<unsigned char>(buffer[b - pos])) << (8 * (b - field));
      buffer[b - pos] = 0;
    }
    crc = Crc32(buffer.data(), n, crc);
    pos += static_cast<std::int64_t>(n);
  }
  if (stored != crc)
    Fail(file, "corrupt map: its CRC-32 is " + std::to_string(crc) + " but it was written with " +
                   std::to_string(stored) + " (the file was altered or damaged after voxfuse wrote it)");
}

struct Layout {
  VdbCheck check;
  std::optional<std::int64_t> checksum_at;
  std::int64_t size = 0;
};

Layout Walk(std::ifstream& in, const fs::path& file) {
  Layout layout;
  layout.size = static_cast<std::int64_t>(fs::file_size(file));
  Cursor c(in, layout.size, file);
  if (layout.size < 8 || c.Get<std::int64_t>("magic number") != kVdbMagic) Fail(file, "not a VDB file (no 'VDB ' magic number)");
  VdbCheck& check = layout.check;
  check.file_version = c.Get<std::uint32_t>("file version");
  if (check.file_version < kOldestVersion)
    Fail(file, "VDB file format version " + std::to_string(check.file_version) + " is older than " +
                   std::to_string(kOldestVersion) + " (OpenVDB 3.0): re-save it with a current OpenVDB");
  c.Skip(8, "library version");
  const bool has_offsets = c.Get<char>("grid offsets flag") != 0;
  c.Skip(36, "UUID");
  layout.checksum_at = CheckMetadata(c, file, /*checksum=*/true);
  check.grid_count = c.Count("grid count");
  if (!has_offsets) return layout;  // grids stream one after another: nothing more to bound without parsing trees
  for (int g = 0; g < check.grid_count; ++g) {
    c.String("grid name");
    c.String("grid type");
    if (check.file_version >= kInstancingVersion) c.String("grid instance parent");
    const auto grid_pos = c.Get<std::int64_t>("grid position");
    const auto block_pos = c.Get<std::int64_t>("grid block position");
    const auto end_pos = c.Get<std::int64_t>("grid end position");
    if (grid_pos != c.pos() || block_pos < grid_pos || end_pos < block_pos || end_pos > layout.size)
      Fail(file, "corrupt VDB file: grid " + std::to_string(g) + " claims bytes " + std::to_string(grid_pos) + " to " +
                     std::to_string(end_pos) + " of a " + std::to_string(layout.size) + "-byte file");
    c.Skip(4, "grid compression flags");
    CheckMetadata(c, file, /*checksum=*/false);
    if (c.pos() > block_pos) Fail(file, "corrupt VDB file: grid " + std::to_string(g) + "'s metadata runs past its tree");
    c.Seek(end_pos, "next grid");
  }
  return layout;
}

}  // namespace

std::uint32_t Crc32(const void* data, std::size_t size, std::uint32_t crc) {
  const auto& t = CrcTables();
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  for (; size >= 8; size -= 8, p += 8) {
    std::uint32_t lo;
    std::uint32_t hi;
    std::memcpy(&lo, p, 4);
    std::memcpy(&hi, p + 4, 4);
    lo ^= crc;  // little-endian hosts only, as the rest of io
    crc = t[7][lo & 0xFF] ^ t[6][(lo >> 8) & 0xFF] ^ t[5][(lo >> 16) & 0xFF] ^ t[4][lo >> 24] ^ t[3][hi & 0xFF] ^
          t[2][(hi >> 8) & 0xFF] ^ t[1][(hi >> 16) & 0xFF] ^ t[0][hi >> 24];
  }
  for (; size > 0; --size, ++p) crc = t[0][(crc ^ *p) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

VdbCheck CheckVdbFile(const fs::path& file, bool require_seal) {
  RequireRegularFile(file, "VDB file");
  std::ifstream in(file, std::ios::binary);
  if (!in) Fail(file, "cannot open VDB file");
  Layout layout = Walk(in, file);
  if (layout.checksum_at) {
    CheckCrc(in, layout.size, *layout.checksum_at, file);
    layout.check.sealed = true;
  } else if (require_seal) {
    Fail(file, std::string("the file carries no voxfuse checksum ('") + kVdbChecksumField +
                   "'), so its grids cannot be checked before OpenVDB reads them");
  }
  return layout.check;
}

void SealVdbFile(const fs::path& file) {
  std::int64_t at = 0;
  std::int64_t size = 0;
  {
    std::ifstream in(file, std::ios::binary);
    if (!in) Fail(file, "cannot reopen the VDB file to seal it");
    const Layout layout = Walk(in, file);
    if (!layout.checksum_at) Fail(file, std::string("cannot seal: no '") + kVdbChecksumField + "' metadata");
    at = *layout.checksum_at;
    size = layout.size;
  }
  std::fstream io(file, std::ios::binary | std::ios::in | std::ios::out);
  std::vector<char> buffer(1 << 20);
  std::uint32_t crc = 0;
  for (std::int64_t pos = 0; pos < size;) {
    const auto n = static_cast<std::size_t>(std::min<std::int64_t>(buffer.size(), size - pos));
    io.read(buffer.data(), static_cast<std::streamsize>(n));
    if (!io) Fail(file, "cannot read the VDB file to seal it");
    crc = Crc32(buffer.data(), n, crc);
    pos += static_cast<std::int64_t>(n);
  }
  const std::uint64_t value = crc;
  io.clear();
  io.seekp(at);
  io.write(reinterpret_cast<const char*>(&value), 8);
  io.flush();
  if (!io) Fail(file, "cannot write the checksum into the VDB file");
}

}  // namespace voxfuse::io::detail
