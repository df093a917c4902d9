# recognition: keypoints, SHOT, matching, grouping, pose, verification, detection on clouds and volumes.
file(GLOB recognition_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxfuse_add_library(recognition SOURCES ${recognition_sources}
  PUBLIC_DEPS voxfuse::core $<TARGET_NAME_IF_EXISTS:voxfuse_registration> $<TARGET_NAME_IF_EXISTS:voxfuse_sim>
              OpenMP::OpenMP_CXX)
