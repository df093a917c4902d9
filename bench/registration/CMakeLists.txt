# bench_registration: point-to-SDF tracking speed, and point-to-plane ICP against PCL 1.13 ICP / GICP side by side.
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree registration)
voxfuse_add_executable(bench_registration SOURCES bench_registration.cpp
  DEPS voxfuse::tracking voxfuse::sim voxfuse::io voxfuse_bench_support benchmark::benchmark ${PCL_LIBRARIES})
target_include_directories(bench_registration SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(bench_registration PRIVATE ${PCL_DEFINITIONS})
