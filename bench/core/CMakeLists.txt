# bench_kdtree: core KdTree queries (the ICP and normal-estimation hot path) against PCL 1.13's KdTreeFLANN.
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree)
voxfuse_add_executable(bench_kdtree SOURCES bench_kdtree.cpp
  DEPS voxfuse::core voxfuse::io voxfuse::registration voxfuse_bench_support benchmark::benchmark ${PCL_LIBRARIES})
target_include_directories(bench_kdtree SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(bench_kdtree PRIVATE ${PCL_DEFINITIONS})
