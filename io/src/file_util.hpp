// Internal helpers shared by the readers: whole-file reads, fast text tokenising, little-endian byte packing.
#pragma once

#include <voxfuse/core/error.hpp>

#include <Eigen/Core>

#include <charconv>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

namespace voxfuse::io::detail {

namespace fs = std::filesystem;

/// Throws voxfuse::Error "<file>: <what>".
[[noreturn]] inline void Fail(const fs::path& file, const std::string& what) {
  throw Error(file.string() + ": " + what);
}

/// Throws unless `file` is an existing regular file; `kind` names the expected content ("PCD file").
void RequireRegularFile(const fs::path& file, const char* kind);

/// The whole file as bytes. @throw voxfuse::Error naming the file when missing or unreadable.
std::string ReadFileBytes(const fs::path& file, const char* kind = "file");

/// Lower-case copy of an extension without the dot (".PLY" -> "ply").
std::string LowerExtension(const fs::path& file);

/// Line-by-line view over a text buffer; strips '\r' so CRLF files read like LF files.
class LineReader {
 public:
  explicit LineReader(std::string_view text, size_t offset = 0) : text_(text), pos_(offset) {}
  /// Next line without its terminator; false at end of text.
  bool Next(std::string_view& line);
  size_t position() const { return pos_; }
  size_t line_number() const { return line_number_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  size_t line_number_ = 0;
};

/// Splits on blanks (space, tab, CR); no empty tokens.
std::vector<std::string_view> SplitWords(std::string_view line);
std::string_view Trim(std::string_view s);

/// Parses a whole token as a number (std::from_chars: no locale, no allocation). False on junk or overflow.
template <typename T>
bool ParseNumber(std::string_view token, T& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  std::from_chars_result r;
  if constexpr (std::is_floating_point_v<T>) {
    r = std::from_chars(token.data(), end, value, std::chars_format::general);
    // from_chars rejects "nan"/"inf" spelled with a sign or in other cases; accept the common spellings.
    if (r.ec != std::errc() && !token.empty()) {
      std::string lower(token);
      for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      const bool negative = lower[0] == '-';
      const std::string body = negative || lower[0] == '+' ? lower.substr(1) : lower;
      if (body == "nan" || body == "-nan") {
        value = std::numeric_limits<T>::quiet_NaN();
        return true;
      }
      if (body == "inf" || body == "infinity") {
        value = negative ? -std::numeric_limits<T>::infinity() : std::numeric_limits<T>::infinity();
        return true;
      }
      return false;
    }
  } else {
    r = std::from_chars(token.data(), end, value);
  }
  return r.ec == std::errc() && r.ptr == end;
}

/// ParseNumber or throw "<file>: <what>: cannot parse '<token>'".
template <typename T>
T ParseOrFail(std::string_view token, const fs::path& file, const std::string& what) {
  T value{};
  if (!ParseNumber(token, value)) Fail(file, what + ": cannot parse '" + std::string(token) + "'");
  return value;
}

/// Fast whitespace-separated number scanner over a big buffer (ASCII point data).
class NumberScanner {
 public:
  NumberScanner(std::string_view text, size_t offset) : p_(text.data() + offset), end_(text.data() + text.size()) {}
  /// Skips blanks and newlines, parses one number; false at end of text or on junk.
  bool Next(double& value);
  bool AtEnd();  ///< true when only whitespace remains
  const char* position() const { return p_; }
  /// Rest of the current line (for skipping extra columns): moves to the start of the next line.
  void SkipLine();

 private:
  const char* p_;
  const char* end_;
};

/// Appends plain-old-data values in native (little-endian on supported platforms) byte order.
class ByteWriter {
 public:
  template <typename T>
  void Put(T value) {
    static_assert(std::is_trivially_copyable_v<T>);
    const size_t n = bytes_.size();
    bytes_.resize(n + sizeof(T));
    std::memcpy(&bytes_[n], &value, sizeof(T));
  }
  void PutText(std::string_view s) { bytes_.append(s); }
  void Reserve(size_t n) { bytes_.reserve(n); }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

/// Reads a POD value at `offset` (native order); caller checks bounds.
template <typename T>
T LoadAt(const char* data) {
  T value;
  std::memcpy(&value, data, sizeof(T));
  return value;
}

template <typename T>
T ByteSwapped(T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

}  // namespace voxfuse::io::detail
