voxfuse_add_test(test_registration_solver SOURCES test_solver.cpp test_trajectory_eval.cpp
  DEPS voxfuse::registration)
voxfuse_add_test(test_register_to_sdf SOURCES test_register_to_sdf.cpp
  DEPS voxfuse::tracking voxfuse::sim)
voxfuse_add_test(test_icp SOURCES test_icp.cpp DEPS voxfuse::registration voxfuse::sim voxfuse::io)
voxfuse_add_test(test_icp_real SOURCES test_icp_real.cpp DEPS voxfuse::registration voxfuse::io)
voxfuse_add_test(test_tracking SOURCES test_tracking.cpp DEPS voxfuse::tracking voxfuse::sim)
voxfuse_add_test(test_tracking_real SOURCES test_tracking_real.cpp DEPS voxfuse::tracking voxfuse::io LABELS slow)
