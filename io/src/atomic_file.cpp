#include <voxfuse/io/atomic_file.hpp>

#include <voxfuse/core/error.hpp>

#include <atomic>
#include <cstdio>
#include <string>
#include <system_error>

#include <fcntl.h>
#include <unistd.h>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;

// ".<stem>.tmp<pid>_<n><ext>" beside the target: hidden, unique per process and call, same extension.
fs::path TemporaryPathFor(const fs::path& path) {
  static std::atomic<unsigned long> counter{0};
  const std::string name = "." + path.stem().string() + ".tmp" + std::to_string(::getpid()) + "_" +
                           std::to_string(counter.fetch_add(1)) + path.extension().string();
  return path.parent_path() / name;
}

bool SyncFile(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  return ::close(fd) == 0 && ok;
}

void RemoveQuietly(const fs::path& path) {
  std::error_code ec;
  fs::remove(path, ec);
}

}  // namespace

void WriteAtomically(const fs::path& path, const std::function<void(const fs::path& temporary)>& write) {
  Require(!path.empty(), "write: empty output path");
  const fs::path folder = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw Error(path.string() + ": cannot write, folder " + folder.string() + " does not exist");
  if (fs::is_directory(path, ec)) throw Error(path.string() + ": cannot write, it is a directory");

  const fs::path temporary = TemporaryPathFor(path);
  try {
    write(temporary);
  } catch (const Error&) {
    RemoveQuietly(temporary);
    throw;
  } catch (const std::exception& e) {
    RemoveQuietly(temporary);
    throw Error(path.string() + ": write failed: " + e.what());
  }
  if (!fs::exists(temporary, ec)) throw Error(path.string() + ": write failed, no data was produced");
  // Flush the data to disk before the rename publishes it, so a crash cannot leave a renamed but empty file.
  if (!SyncFile(temporary)) {
    RemoveQuietly(temporary);
    throw Error(path.string() + ": write failed, cannot flush " + temporary.string() + " to disk");
  }
  fs::rename(temporary, path, ec);
  if (ec) {
    RemoveQuietly(temporary);
    throw Error(path.string() + ": cannot replace file: " + ec.message());
  }
}

void WriteFileAtomically(const fs::path& path, std::string_view bytes) {
  WriteAtomically(path, [&](const fs::path& temporary) {
    std::FILE* file = std::fopen(temporary.c_str(), "wb");
    if (!file) throw Error(path.string() + ": cannot open temporary file " + temporary.string() + " for writing");
    const size_t written = bytes.empty() ? 0 : std::fwrite(bytes.data(), 1, bytes.size(), file);
    const bool flushed = std::fflush(file) == 0;
    const bool closed = std::fclose(file) == 0;
    if (written != bytes.size() || !flushed || !closed)
      throw Error(path.string() + ": write failed after " + std::to_string(written) + " of " +
                  std::to_string(bytes.size()) + " bytes (disk full?)");
  });
}

}  // namespace voxfuse::io
