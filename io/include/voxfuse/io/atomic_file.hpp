// Atomic file replacement: every writer in io/ goes through here, so a failed write never damages an existing file.
#pragma once

#include <filesystem>
#include <functional>
#include <string_view>

namespace voxfuse::io {

/// Writes `path` by calling `write(temporary)` on a fresh temporary path in the same folder (same extension, so
/// format-by-extension writers such as OpenCV work), then renames it over `path` (atomic on POSIX).
/// `write` must create the temporary file or throw. On any failure the temporary is removed, `path` is left
/// untouched, and voxfuse::Error naming `path` is thrown (a voxfuse::Error from `write` is passed through).
/// @throw voxfuse::Error if the folder does not exist, `write` fails, or the rename fails.
void WriteAtomically(const std::filesystem::path& path,
                     const std::function<void(const std::filesystem::path& temporary)>& write);

/// Atomically replaces `path` with exactly `bytes` (flushed and checked before the rename).
/// @throw voxfuse::Error naming `path` on any I/O failure.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view bytes);

}  // namespace voxfuse::io
