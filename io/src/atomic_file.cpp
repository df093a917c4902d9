#include <voxfuse/io/atomic_file.hpp>

#include <voxfuse/core/error.hpp>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <mutex>
#include <set>
#include <string>
#include <system_error>

#include <fcntl.h>
#include <signal.h>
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

bool AllDigits(const std::string& s, size_t begin, size_t end) {
  if (begin >= end) return false;
  for (size_t i = begin; i < end; ++i)
    if (s[i] < '0' || s[i] > '9') return false;
  return true;
}

/// The writer's pid when `name` has TemporaryPathFor's form ".<stem>.tmp<pid>_<n><ext>" (ext empty or a dot and
/// no further dot), else -1. The stem may itself contain ".tmp" (and the extension be ".tmp"), so every
/// occurrence is tried from the last.
long TemporaryWriterPid(const std::string& name) {
  if (name.size() < 8 || name[0] != '.') return -1;
  for (size_t tmp = name.rfind(".tmp"); tmp != std::string::npos && tmp > 0; tmp = name.rfind(".tmp", tmp - 1)) {
    const size_t underscore = name.find('_', tmp + 4);
    if (underscore == std::string::npos || !AllDigits(name, tmp + 4, underscore) || underscore - (tmp + 4) > 9)
      continue;
    const size_t ext = name.find('.', underscore + 1);
    if (!AllDigits(name, underscore + 1, ext == std::string::npos ? name.size() : ext)) continue;
    if (ext != std::string::npos && name.find('.', ext + 1) != std::string::npos) continue;
    return std::stol(name.substr(tmp + 4, underscore - (tmp + 4)));
  }
  return -1;
}

/// True unless the process `pid` certainly does not exist (kill(pid, 0) says ESRCH; EPERM means it exists).
bool ProcessMayExist(long pid) {
  if (pid <= 0) return true;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH;
}

/// Cleans `folder` the first time this process writes into it: stale temporaries only appear when a writer dies,
/// so once per folder keeps writers of thousands of files into one folder from rescanning it every time.
void RemoveStaleTemporariesOnce(const fs::path& folder) {
  static std::mutex mutex;
  static std::set<std::string> cleaned;
  std::error_code ec;
  const fs::path key = fs::absolute(folder, ec);
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (!cleaned.insert((ec ? folder : key).lexically_normal().string()).second) return;
  }
  RemoveStaleTemporaries(folder);
}

}  // namespace

size_t RemoveStaleTemporaries(const fs::path& folder) {
  size_t removed = 0;
  std::error_code ec;
  fs::directory_iterator it(folder, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const long pid = TemporaryWriterPid(name);
    if (pid < 0 || pid == static_cast<long>(::getpid())) continue;  // not ours, or a write in progress here
    std::error_code type_ec;
    if (!it->is_regular_file(type_ec) || ProcessMayExist(pid)) continue;
    std::error_code remove_ec;
    if (fs::remove(it->path(), remove_ec)) ++removed;
  }
  return removed;
}

void WriteAtomically(const fs::path& path, const std::function<void(const fs::path& temporary)>& write) {
  Require(!path.empty(), "write: empty output path");
  const fs::path folder = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw Error(path.string() + ": cannot write, folder " + folder.string() + " does not exist");
  if (fs::is_directory(path, ec)) throw Error(path.string() + ": cannot write, it is a directory");

  RemoveStaleTemporariesOnce(folder);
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
