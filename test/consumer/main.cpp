// Fuses a synthetic view of a wall 1 m away and checks the mesh lands on it: proves the installed
// headers and libraries link and work from outside the source tree.
#include <voxfuse/core/mesh.hpp>
#include <voxfuse/fusion/integrate_depth.hpp>

#include <cmath>
#include <iostream>

int main() {
  voxfuse::Volume volume(voxfuse::VolumeConfig{0.02, 0.06, "m"});
  voxfuse::PinholeCamera camera{64, 48, 50.0, 50.0, 31.5, 23.5};
  voxfuse::DepthImage depth(camera.width, camera.height, 1.0f);
  voxfuse::IntegrateDepth(volume, depth, camera, voxfuse::Pose::Identity());
  const voxfuse::TriangleMesh mesh = voxfuse::ExtractMesh(volume);
  double worst = 0.0;
  for (const auto& v : mesh.vertices) worst = std::max(worst, std::abs(v.z() - 1.0));
  std::cout << "voxfuse_consumer: " << mesh.vertices.size() << " vertices, max |z - 1| = " << worst << " m\n";
  return (!mesh.vertices.empty() && worst < 0.01) ? 0 : 1;
}
