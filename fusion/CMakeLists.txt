# fusion writes into core's Volume: TSDF integration of depth images and lidar scans, and the DEM.
file(GLOB fusion_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxfuse_add_library(fusion SOURCES ${fusion_sources} PUBLIC_DEPS voxfuse::core)
