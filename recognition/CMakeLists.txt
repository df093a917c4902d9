# recognition: keypoints, SHOT, matching, grouping, pose, verification, detection on clouds and volumes.
# Public headers use core and registration (refinement configs); OpenMP only inside the sources.
file(GLOB recognition_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxfuse_add_library(recognition SOURCES ${recognition_sources}
  PUBLIC_DEPS voxfuse::core voxfuse::registration
  PRIVATE_DEPS OpenMP::OpenMP_CXX)
