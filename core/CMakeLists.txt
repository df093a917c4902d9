# core knows Eigen, OpenVDB and OpenMP only: no files, no sensors.
file(GLOB core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxfuse_add_library(core SOURCES ${core_sources}
  PUBLIC_DEPS Eigen3::Eigen OpenVDB::openvdb TBB::tbb OpenMP::OpenMP_CXX)
