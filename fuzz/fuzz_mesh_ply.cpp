// Fuzz target: meshes as PLY.
#include "fuzz_input.hpp"

#include <voxfuse/io/mesh_io.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = voxfuse::fuzz::InputFile(data, size, "mesh.ply");
  return voxfuse::fuzz::Run([&] { voxfuse::io::ReadMesh(file); });
}
