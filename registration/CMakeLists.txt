# registration reads a Volume or clouds and returns a RegistrationResult; core only.
voxfuse_add_library(registration
  SOURCES src/gauss_newton.cpp src/register_to_sdf.cpp src/cloud_prep.cpp src/local_geometry.cpp src/icp.cpp
          src/trajectory_eval.cpp
  PUBLIC_DEPS voxfuse::core)

# tracking closes the loop with fusion (register each frame, then integrate it), so it is its own library.
if(TARGET voxfuse_fusion)
  voxfuse_add_library(tracking SOURCES src/tracking.cpp PUBLIC_DEPS voxfuse::registration voxfuse::fusion)
endif()
