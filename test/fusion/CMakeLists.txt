voxfuse_add_test(test_fusion_depth SOURCES test_integrate_depth.cpp test_depth_behaviour.cpp DEPS voxfuse::fusion voxfuse::sim)
