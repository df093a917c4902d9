#include "file_util.hpp"

#include <cctype>
#include <cstdio>
#include <cstdlib>

namespace voxfuse::io::detail {

void RequireRegularFile(const fs::path& file, const char* kind) {
  std::error_code ec;
  const auto status = fs::status(file, ec);
  if (ec || !fs::exists(status)) Fail(file, std::string("no such ") + kind);
  if (fs::is_directory(status)) Fail(file, std::string("is a directory, expected a ") + kind);
}

std::string ReadFileBytes(const fs::path& file, const char* kind) {
  RequireRegularFile(file, kind);
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (!f) Fail(file, std::string("cannot open ") + kind + " for reading");
  std::string bytes;
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (!ec) bytes.reserve(size);
  char buffer[1 << 16];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof(buffer), f)) > 0) bytes.append(buffer, n);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) Fail(file, std::string("read error in ") + kind);
  return bytes;
}

std::string LowerExtension(const fs::path& file) {
  std::string ext = file.extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

bool LineReader::Next(std::string_view& line) {
  if (pos_ >= text_.size()) return false;
  size_t end = text_.find('\n', pos_);
  const size_t next = end == std::string_view::npos ? text_.size() : end + 1;
  if (end == std::string_view::npos) end = text_.size();
  line = text_.substr(pos_, end - pos_);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  pos_ = next;
  ++line_number_;
  return true;
}

std::vector<std::string_view> SplitWords(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    size_t j = i;
    while (j < line.size() && !(line[j] == ' ' || line[j] == '\t' || line[j] == '\r')) ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

namespace {
bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }
}  // namespace

bool NumberScanner::Next(double& value) {
  while (p_ < end_ && IsSpace(*p_)) ++p_;
  if (p_ >= end_) return false;
  const char* start = p_;
  while (p_ < end_ && !IsSpace(*p_)) ++p_;
  return ParseNumber(std::string_view(start, static_cast<size_t>(p_ - start)), value);
}

bool NumberScanner::AtEnd() {
  while (p_ < end_ && IsSpace(*p_)) ++p_;
  return p_ >= end_;
}

void NumberScanner::SkipLine() {
  while (p_ < end_ && *p_ != '\n') ++p_;
  if (p_ < end_) ++p_;
}

}  // namespace voxfuse::io::detail
