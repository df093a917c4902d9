// Where benchmarks find real data: $VOXFUSE_DATA_DIR, else ../shared/data beside the source tree.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

namespace voxfuse::bench {

inline std::filesystem::path DataPath(const std::string& relative) {
  const char* env = std::getenv("VOXFUSE_DATA_DIR");
  std::filesystem::path root =
      (env && *env) ? std::filesystem::path(env) : std::filesystem::path(VOXFUSE_DEFAULT_DATA_DIR);
  return root / relative;
}

/// True when the dataset exists; otherwise says so on stderr (the caller then skips its benchmark).
inline bool HaveData(const std::string& relative) {
  if (std::filesystem::exists(DataPath(relative))) return true;
  std::cerr << "dataset missing: " << DataPath(relative) << " (set VOXFUSE_DATA_DIR)\n";
  return false;
}

}  // namespace voxfuse::bench
