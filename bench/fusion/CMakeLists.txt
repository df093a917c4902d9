# bench_fusion: voxfuse depth/lidar integration, side by side with Open3D's VoxelBlockGrid (depth) and
# VDBFusion's VDBVolume (lidar) when they are available; mesh_accuracy: point-to-mesh distances for accuracy.sh.
find_package(Open3D QUIET)
set(VOXFUSE_VDBFUSION_DIR "${PROJECT_SOURCE_DIR}/../shared/peers/vdbfusion" CACHE PATH
    "VDBFusion peer sources (a folder with a CMakeLists.txt defining vdbfusion_peer); the lidar peer rows need it")
voxfuse_add_executable(bench_fusion SOURCES bench_fusion.cpp bench_depth.cpp bench_lidar.cpp
  DEPS voxfuse::fusion voxfuse::io voxfuse::sim voxfuse_bench_support benchmark::benchmark)
if(Open3D_FOUND)
  target_sources(bench_fusion PRIVATE bench_open3d.cpp)
  target_link_libraries(bench_fusion PRIVATE Open3D::Open3D)
  target_compile_definitions(bench_fusion PRIVATE VOXFUSE_HAVE_OPEN3D=1)
  voxfuse_add_executable(open3d_fuse_depth SOURCES open3d_fuse_depth.cpp DEPS voxfuse::io Open3D::Open3D)
  message(STATUS "bench_fusion: Open3D ${Open3D_VERSION} found, VoxelBlockGrid peer enabled")
else()
  message(STATUS "bench_fusion: Open3D not found, building without the VoxelBlockGrid peer")
endif()
if(EXISTS "${VOXFUSE_VDBFUSION_DIR}/CMakeLists.txt")
  if(NOT TARGET vdbfusion_peer)
    add_subdirectory("${VOXFUSE_VDBFUSION_DIR}" "${CMAKE_BINARY_DIR}/peers/vdbfusion")
  endif()
  target_sources(bench_fusion PRIVATE bench_vdbfusion.cpp)
  target_link_libraries(bench_fusion PRIVATE vdbfusion_peer)
  target_compile_definitions(bench_fusion PRIVATE VOXFUSE_HAVE_VDBFUSION=1)
  message(STATUS "bench_fusion: VDBFusion peer found in ${VOXFUSE_VDBFUSION_DIR}, lidar peer rows enabled")
else()
  message(STATUS "bench_fusion: VDBFusion peer not found in ${VOXFUSE_VDBFUSION_DIR} "
                 "(set VOXFUSE_VDBFUSION_DIR), building without the lidar peer rows")
endif()
find_package(OpenMP REQUIRED)
voxfuse_add_executable(mesh_accuracy SOURCES mesh_accuracy.cpp DEPS voxfuse::io OpenMP::OpenMP_CXX)
# bounded_run: 10,000 simulated lidar frames along a long path with a bounded map (EvictBeyondRadius); memory at
# checkpoints (RESULTS.md, "Bounded map").
voxfuse_add_executable(bounded_run SOURCES bounded_run.cpp DEPS voxfuse::fusion voxfuse::sim)
