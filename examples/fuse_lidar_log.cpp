// Fuses a KITTI-layout lidar log (velodyne/*.bin + poses.txt [+ calib.txt]) into a TSDF map and saves it.
//   fuse_lidar_log LOG_DIR OUT_MAP.vdb [VOXEL_M]
#include <voxfuse/fusion/integrate.hpp>
#include <voxfuse/io/kitti.hpp>
#include <voxfuse/io/vdb_io.hpp>

#include <cstdlib>
#include <iostream>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: fuse_lidar_log LOG_DIR OUT_MAP.vdb [VOXEL_M]\n";
    return 2;
  }
  try {
    const double voxel_m = argc > 3 ? std::atof(argv[3]) : 0.1;
    const voxfuse::io::KittiLog log = voxfuse::io::ReadKittiLog(argv[1]);
    if (log.T_world_velo.size() != log.scan_paths.size()) {
      std::cerr << "error: " << argv[1] << " has no poses.txt\n";
      return 1;
    }
    voxfuse::Volume volume({voxel_m, 3.0 * voxel_m});
    size_t points = 0;
    for (size_t i = 0; i < log.scan_paths.size(); ++i) {
      const voxfuse::PointCloud scan = voxfuse::io::ReadKittiScan(log.scan_paths[i]);
      points += voxfuse::IntegrateScan(volume, scan, log.T_world_velo[i]).points;
    }
    voxfuse::io::SaveVolume(volume, argv[2]);
    std::cout << log.scan_paths.size() << " scans, " << points << " points -> " << volume.ActiveVoxelCount()
              << " voxels in " << argv[2] << "\n";
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
