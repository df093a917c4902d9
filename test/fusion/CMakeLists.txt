voxfuse_add_test(test_fusion_depth SOURCES test_integrate_depth.cpp test_depth_behaviour.cpp DEPS voxfuse::fusion voxfuse::sim)
voxfuse_add_test(test_fusion_scan SOURCES test_integrate_scan.cpp DEPS voxfuse::fusion voxfuse::sim)
voxfuse_add_test(test_fusion_real SOURCES test_fusion_real.cpp DEPS voxfuse::fusion voxfuse::io voxfuse::core LABELS slow)
