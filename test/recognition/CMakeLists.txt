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
