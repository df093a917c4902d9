# bench_io: cloud and depth-image readers against PCL 1.13's PCD/PLY readers and OpenCV, on the real datasets.
enable_language(C)  # PCL -> VTK -> MPI::MPI_C needs the C language enabled
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
voxfuse_add_executable(bench_io SOURCES bench_io.cpp
  DEPS voxfuse::io voxfuse_bench_support benchmark::benchmark ${PCL_LIBRARIES} opencv_imgcodecs opencv_core)
target_include_directories(bench_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(bench_io PRIVATE ${PCL_DEFINITIONS})
