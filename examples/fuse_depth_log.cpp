// Fuses a 7-Scenes or TUM depth log into a TSDF map and writes its mesh.
//   fuse_depth_log LOG_DIR OUT_MESH.ply [VOXEL_M]
#include <voxfuse/core/mesh.hpp>
#include <voxfuse/fusion/integrate.hpp>
#include <voxfuse/io/depth_log.hpp>
#include <voxfuse/io/mesh_io.hpp>

#include <cstdlib>
#include <iostream>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: fuse_depth_log LOG_DIR OUT_MESH.ply [VOXEL_M]\n";
    return 2;
  }
  try {
    const double voxel_m = argc > 3 ? std::atof(argv[3]) : 0.02;
    const voxfuse::io::DepthLog log = voxfuse::io::ReadDepthLog(argv[1]);
    voxfuse::Volume volume({voxel_m, 3.0 * voxel_m});
    voxfuse::DepthIntegrationConfig config;
    config.max_depth_m = 5.0;
    for (size_t i = 0; i < log.frames.size(); ++i) {
      if (!log.frames[i].T_world_camera) continue;  // no pose for this frame
      const voxfuse::DepthImage depth = voxfuse::io::LoadDepthFrame(log, i);
      voxfuse::IntegrateDepth(volume, depth, log.camera, *log.frames[i].T_world_camera, config);
    }
    const voxfuse::TriangleMesh mesh = voxfuse::ExtractMesh(volume);
    voxfuse::io::WriteMeshPly(mesh, argv[2]);
    std::cout << log.frames.size() << " frames -> " << volume.ActiveVoxelCount() << " voxels, " << mesh.triangles.size()
              << " triangles in " << argv[2] << "\n";
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
