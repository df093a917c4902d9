// Harness for the readers' fuzz targets. voxfuse's readers take paths, so each input is written to a scratch file
// (one per process, in /dev/shm when it exists) and the reader runs on it. A voxfuse::Error is the expected outcome
// for bad bytes; any other exception, a crash, a leak of time or memory is a finding that libFuzzer reports.
#pragma once

#include <voxfuse/core/error.hpp>

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace voxfuse::fuzz {

inline std::filesystem::path ScratchRoot() {
  static const std::filesystem::path root = [] {
    const std::filesystem::path shm = "/dev/shm";
    auto dir = (std::filesystem::is_directory(shm) ? shm : std::filesystem::temp_directory_path()) /
               ("voxfuse_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    return dir;
  }();
  return root;
}

inline void WriteBytes(const std::filesystem::path& file, std::string_view bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

/// The input as one file named `name` in the scratch folder.
inline std::filesystem::path InputFile(const std::uint8_t* data, std::size_t size, const std::string& name) {
  const auto file = ScratchRoot() / name;
  WriteBytes(file, std::string_view(reinterpret_cast<const char*>(data), size));
  return file;
}

/// Folder layouts (depth and lidar logs): the input holds the folder's files one after another, separated by
/// kFileSeparator, written under `names` in order (missing parts are absent files). Returns the folder.
inline constexpr std::string_view kFileSeparator = "\n--voxfuse-file--\n";
inline std::filesystem::path InputFolder(const std::uint8_t* data, std::size_t size,
                                         const std::vector<std::string>& names) {
  const auto dir = ScratchRoot() / "log";
  std::filesystem::remove_all(dir);
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  for (const auto& name : names) {
    const auto file = dir / name;
    std::filesystem::create_directories(file.parent_path());
    const auto end = rest.find(kFileSeparator);
    WriteBytes(file, rest.substr(0, end));
    if (end == std::string_view::npos) break;
    rest.remove_prefix(end + kFileSeparator.size());
  }
  return dir;
}

/// Runs `read`; voxfuse::Error is a clean refusal, everything else propagates to libFuzzer.
template <class Read>
int Run(Read&& read) {
  try {
    read();
  } catch (const voxfuse::Error&) {
  }
  return 0;
}

}  // namespace voxfuse::fuzz
