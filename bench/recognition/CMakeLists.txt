# Recognition benchmarks and evaluation programs.

# bench_shot (recognition A): voxfuse ComputeShot vs PCL SHOTEstimationOMP, same input and threads; keypoint timings.
find_package(PCL 1.13 QUIET COMPONENTS common kdtree search features)
if(PCL_FOUND)
  voxfuse_add_executable(bench_shot SOURCES bench_shot.cpp
    DEPS voxfuse::recognition voxfuse::io voxfuse_bench_support benchmark::benchmark ${PCL_LIBRARIES})
  target_include_directories(bench_shot SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
endif()
