# Recognition tests. PCL 1.13 is the reference (oracle) for SHOT; real clouds are read with voxfuse io.
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search features)

voxfuse_add_test(test_features_search
  SOURCES test_features_search.cpp
  DEPS voxfuse::recognition)

voxfuse_add_test(test_features_keypoints
  SOURCES test_features_keypoints.cpp
  DEPS voxfuse::recognition voxfuse::io)

voxfuse_add_test(test_features_shot
  SOURCES test_features_shot.cpp
  DEPS voxfuse::recognition voxfuse::io ${PCL_LIBRARIES})
target_include_directories(test_features_shot SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

# Detection (recognition B): matching, grouping, RANSAC on synthetic data; the simulator engine; real data.
voxfuse_add_test(test_detect_matching
  SOURCES test_detect_matching.cpp
  DEPS voxfuse::recognition)
if(TARGET voxfuse_fusion)
  voxfuse_add_test(test_detect_sim
    SOURCES test_detect_sim.cpp
    DEPS voxfuse::recognition voxfuse::fusion voxfuse::sim
    LABELS slow)
endif()
voxfuse_add_test(test_detect_real
  SOURCES test_detect_real.cpp
  DEPS voxfuse::recognition voxfuse::io
  LABELS slow)
voxfuse_add_test(test_detect_global
  SOURCES test_detect_global.cpp
  DEPS voxfuse::recognition voxfuse::io
  LABELS slow)
