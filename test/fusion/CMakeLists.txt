voxfuse_add_test(test_fusion_depth SOURCES test_integrate_depth.cpp test_depth_behaviour.cpp DEPS voxfuse::fusion voxfuse::sim)
voxfuse_add_test(test_fusion_scan SOURCES test_integrate_scan.cpp DEPS voxfuse::fusion voxfuse::sim)
voxfuse_add_test(test_fusion_real SOURCES test_fusion_real.cpp DEPS voxfuse::fusion voxfuse::io voxfuse::core LABELS slow)
# DEM: map statistics, simulator terrain, real LAS tile.
voxfuse_add_test(test_dem_map SOURCES test_elevation_map.cpp DEPS voxfuse::fusion)
voxfuse_add_test(test_dem_sim SOURCES test_dem_sim.cpp DEPS voxfuse::fusion voxfuse::sim)
voxfuse_add_test(test_dem_las SOURCES test_dem_las.cpp DEPS voxfuse::fusion voxfuse::io)
# Bounded maps: eviction beyond a radius around the sensor.
voxfuse_add_test(test_bounded_map SOURCES test_bounded_map.cpp DEPS voxfuse::fusion voxfuse::sim)
