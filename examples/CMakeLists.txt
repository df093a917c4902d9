# Short programs using only the public library API.
if(TARGET voxfuse::fusion AND TARGET voxfuse::io)
  voxfuse_add_executable(fuse_depth_log SOURCES fuse_depth_log.cpp DEPS voxfuse::fusion voxfuse::io)
  voxfuse_add_executable(fuse_lidar_log SOURCES fuse_lidar_log.cpp DEPS voxfuse::fusion voxfuse::io)
endif()
