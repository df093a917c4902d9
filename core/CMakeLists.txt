# core knows Eigen, OpenVDB and OpenMP only: no files, no sensors.
voxfuse_add_library(core
  SOURCES src/types.cpp src/volume.cpp src/sampler.cpp src/mesh.cpp src/surface_points.cpp src/raycast.cpp
  PUBLIC_DEPS Eigen3::Eigen OpenVDB::openvdb OpenMP::OpenMP_CXX)
