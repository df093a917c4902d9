# bench_fusion: voxfuse depth/lidar integration, side by side with Open3D's VoxelBlockGrid when available.
find_package(Open3D QUIET)
voxfuse_add_executable(bench_fusion SOURCES bench_fusion.cpp bench_depth.cpp bench_scan.cpp
  DEPS voxfuse::fusion voxfuse::io voxfuse::sim voxfuse_bench_support benchmark::benchmark)
if(Open3D_FOUND)
  target_sources(bench_fusion PRIVATE bench_open3d.cpp)
  target_link_libraries(bench_fusion PRIVATE Open3D::Open3D)
  target_compile_definitions(bench_fusion PRIVATE VOXFUSE_HAVE_OPEN3D=1)
  message(STATUS "bench_fusion: Open3D ${Open3D_VERSION} found, VoxelBlockGrid peer enabled")
else()
  message(STATUS "bench_fusion: Open3D not found, building without the VoxelBlockGrid peer")
endif()
