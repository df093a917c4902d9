// Inputs the fuzzers (fuzz/, scripts/fuzz.sh) found crashing a reader, one folder per fuzz target under
// test/io/fuzz_regressions/. Each must now be refused with a voxfuse::Error naming the file (or read).
#include <voxfuse/core/error.hpp>
#include <voxfuse/io/las.hpp>
#include <voxfuse/io/point_cloud_io.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <map>
#include <string>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;

TEST(FuzzRegressions, EveryFoundInputIsRefusedCleanly) {
  const fs::path root = fs::path(VOXFUSE_FUZZ_REGRESSIONS);
  // Fuzz target -> the reader it drives (the file keeps the extension the target gave it).
  const std::map<std::string, std::function<void(const fs::path&)>> readers = {
      {"laz", [](const fs::path& f) { ReadLas(f); }},
      {"las", [](const fs::path& f) { ReadLas(f); }},
      {"pcd", [](const fs::path& f) { ReadPcd(f); }},
      {"ply_cloud", [](const fs::path& f) { ReadPly(f); }},
  };
  size_t files = 0;
  for (const auto& target : fs::directory_iterator(root)) {
    const auto reader = readers.find(target.path().filename().string());
    ASSERT_NE(reader, readers.end()) << "no reader for regression folder " << target.path();
    for (const auto& input : fs::directory_iterator(target.path())) {
      ++files;
      try {
        reader->second(input.path());
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(input.path().string()), std::string::npos) << e.what();
      }
    }
  }
  EXPECT_GE(files, 1u);
  RecordProperty("regression_inputs", static_cast<int>(files));
}

}  // namespace
}  // namespace voxfuse::io
