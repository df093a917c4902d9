# Ground-truth scenes and virtual sensors; used by tests, the demo and model scanning, never by core.
voxfuse_add_library(sim
  SOURCES src/scene.cpp src/shapes.cpp src/engine_scene.cpp src/room_scene.cpp src/terrain_scene.cpp
          src/depth_camera.cpp src/lidar.cpp src/viewpoints.cpp
  PUBLIC_DEPS voxfuse::core)
