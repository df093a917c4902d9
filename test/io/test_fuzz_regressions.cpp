// Inputs the fuzzers (fuzz/, scripts/fuzz.sh) found crashing a reader, one folder per fuzz target under
// test/io/fuzz_regressions/. Each must now be refused with a voxfuse::Error naming the file (or read).
#include <voxfuse/core/error.hpp>
#include <voxfuse/io/image_io.hpp>
#include <voxfuse/io/imu_csv.hpp>
#include <voxfuse/io/kitti.hpp>
#include <voxfuse/io/las.hpp>
#include <voxfuse/io/mesh_io.hpp>
#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/io/vdb_io.hpp>
#include <voxfuse/stereo/calibration.hpp>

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
  // Fuzz target -> the reader it drives, called as in fuzz/fuzz_<target>.cpp (the file keeps the extension the
  // target gave it).
  const auto mesh = [](const fs::path& f) { ReadMesh(f); };
  const std::map<std::string, std::function<void(const fs::path&)>> readers = {
      {"laz", [](const fs::path& f) { ReadLas(f); }},
      {"las", [](const fs::path& f) { ReadLas(f); }},
      {"pcd", [](const fs::path& f) { ReadPcd(f); }},
      {"ply_cloud", [](const fs::path& f) { ReadPly(f); }},
      {"depth_png", [](const fs::path& f) { ReadDepthPng(f, 1000.0); }},
      {"imu_csv", [](const fs::path& f) { ReadEurocImuCsv(f); }},
      {"kitti_scan", [](const fs::path& f) { ReadKittiScan(f); }},
      {"mesh_obj", mesh},
      {"mesh_ply", mesh},
      {"mesh_stl", mesh},
      {"vdb", [](const fs::path& f) { LoadVolume(f, UnsealedMaps::kRefuse); }},
      {"euroc_calib", [](const fs::path& f) { stereo::ReadEurocCamera(f); }},
      {"kitti_calib", [](const fs::path& f) { stereo::ReadKittiStereo(f, 1241, 376); }},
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
