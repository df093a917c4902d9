voxfuse_add_test(test_core SOURCES test_volume.cpp test_sampler.cpp test_mesh.cpp test_raycast.cpp test_kdtree_bounded.cpp DEPS voxfuse::core voxfuse::sim)
voxfuse_add_test(test_core_kdtree_normals SOURCES test_kdtree.cpp test_normals.cpp DEPS voxfuse::core)
