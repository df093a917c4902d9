voxfuse_add_test(test_sim
  SOURCES test_shapes.cpp test_sensors.cpp test_scenes.cpp
  DEPS voxfuse::sim)
