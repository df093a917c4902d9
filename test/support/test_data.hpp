// Where the real datasets live for tests: $VOXFUSE_DATA_DIR, else ../shared/data beside the source tree.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace voxfuse::test {

inline std::filesystem::path DataDir() {
  if (const char* env = std::getenv("VOXFUSE_DATA_DIR"); env && *env) return env;
  return VOXFUSE_DEFAULT_DATA_DIR;
}

inline std::filesystem::path DataPath(const std::string& relative) { return DataDir() / relative; }

/// A fresh, empty scratch folder for one test.
inline std::filesystem::path ScratchDir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("voxfuse_test_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace voxfuse::test

/// Skips the current test, saying which dataset is missing and how to point the tests at it.
#define VOXFUSE_REQUIRE_DATA(relative)                                                \
  do {                                                                                \
    const auto vf_path_ = ::voxfuse::test::DataPath(relative);                        \
    if (!std::filesystem::exists(vf_path_))                                           \
      GTEST_SKIP() << "dataset missing: " << vf_path_                                 \
                   << " (set VOXFUSE_DATA_DIR to the folder holding ../shared/data)"; \
  } while (0)
