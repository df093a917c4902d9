// Atomic file replacement: every writer in io/ goes through here, so a failed write never damages an existing file.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string_view>

namespace voxfuse::io {

/// Writes `path` by calling `write(temporary)` on a fresh temporary path in the same folder (same extension, so
/// format-by-extension writers such as OpenCV work), then renames it over `path` (atomic on POSIX).
/// `write` must create the temporary file or throw. On any failure the temporary is removed, `path` is left
/// untouched, and voxfuse::Error naming `path` is thrown (a voxfuse::Error from `write` is passed through).
/// A writer killed mid-write leaves its temporary behind; the first WriteAtomically of a process into a folder
/// removes such leftovers there (RemoveStaleTemporaries).
/// @throw voxfuse::Error if the folder does not exist, `write` fails, or the rename fails.
void WriteAtomically(const std::filesystem::path& path,
                     const std::function<void(const std::filesystem::path& temporary)>& write);

/// Atomically replaces `path` with exactly `bytes` (flushed and checked before the rename).
/// @throw voxfuse::Error naming `path` on any I/O failure.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view bytes);

/// Removes the temporaries that dead writers left in `folder`: regular files named exactly like WriteAtomically's
/// temporaries (".<stem>.tmp<pid>_<n><ext>") whose writer pid is not a live process on this machine (kill(pid, 0)
/// fails with ESRCH). Temporaries of live processes, of this process and every other file are left alone.
/// Caveat: in a folder shared with another machine or pid namespace a pid that is dead here may be alive there;
/// removing such a temporary makes that writer's save fail with an error, it never damages the target file.
/// Returns how many files were removed; errors (unreadable folder, a file removed meanwhile) are skipped.
size_t RemoveStaleTemporaries(const std::filesystem::path& folder);

}  // namespace voxfuse::io
