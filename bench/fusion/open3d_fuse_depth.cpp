// Open3D's reference fusion for accuracy.sh: the legacy ScalableTSDFVolume (the peer whose depth_consistency.py
// figures issue #12 quotes) over a 7-Scenes-layout log, depth truncated at MAX_DEPTH (default 5 m, voxfuse
// fuse's default), no colour; writes the extracted mesh as PLY so mesh_accuracy measures it as voxfuse's.
//   open3d_fuse_depth DATA_DIR VOXEL_M TRUNC_M MESH_PLY [MAX_DEPTH_M]
#include <voxfuse/io/depth_log.hpp>

#include <open3d/Open3D.h>

#include <cstdio>
#include <iostream>
#include <string>

int main(int argc, char** argv) {
  if (argc != 5 && argc != 6) {
    std::cerr << "usage: open3d_fuse_depth DATA_DIR VOXEL_M TRUNC_M MESH_PLY [MAX_DEPTH_M]\n";
    return 2;
  }
  try {
    const voxfuse::io::DepthLog log = voxfuse::io::ReadDepthLog(argv[1]);
    const double voxel = std::stod(argv[2]), trunc = std::stod(argv[3]);
    const double max_depth = argc == 6 ? std::stod(argv[5]) : 5.0;
    const voxfuse::PinholeCamera& c = log.camera;
    const open3d::camera::PinholeCameraIntrinsic intrinsic(c.width, c.height, c.fx, c.fy, c.cx, c.cy);
    open3d::pipelines::integration::ScalableTSDFVolume volume(
        voxel, trunc, open3d::pipelines::integration::TSDFVolumeColorType::NoColor);
    size_t frames = 0;
    for (size_t i = 0; i < log.frames.size(); ++i) {
      if (!log.frames[i].T_world_camera) continue;
      const voxfuse::DepthImage depth = voxfuse::io::LoadDepthFrame(log, i);
      open3d::geometry::RGBDImage rgbd;
      rgbd.depth_.Prepare(depth.width, depth.height, 1, 4);
      rgbd.color_.Prepare(depth.width, depth.height, 1, 4);
      float* d = rgbd.depth_.PointerAs<float>();
      for (size_t k = 0; k < depth.data.size(); ++k) d[k] = depth.data[k] <= max_depth ? depth.data[k] : 0.0f;
      volume.Integrate(rgbd, intrinsic, log.frames[i].T_world_camera->inverse().matrix());
      ++frames;
    }
    const auto mesh = volume.ExtractTriangleMesh();
    if (!open3d::io::WriteTriangleMesh(argv[4], *mesh))
      throw std::runtime_error(std::string(argv[4]) + ": write failed");
    std::printf("{\"frames\": %zu, \"vertices\": %zu, \"triangles\": %zu}\n", frames, mesh->vertices_.size(),
                mesh->triangles_.size());
  } catch (const std::exception& e) {
    std::cerr << "open3d_fuse_depth: " << e.what() << "\n";
    return 1;
  }
}
