# Recognition benchmarks against PCL 1.13 (the tuning programs are in tools/recognition).
find_package(PCL 1.13 QUIET COMPONENTS common io kdtree search features filters recognition)
if(PCL_FOUND)
  # bench_detect: voxfuse DetectPart vs PCL's correspondence-grouping pipeline on the milk-carton scene.
  voxfuse_add_executable(bench_detect SOURCES bench_detect.cpp
    DEPS voxfuse::recognition voxfuse::io voxfuse_bench_support benchmark::benchmark ${PCL_LIBRARIES})
  target_include_directories(bench_detect SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  # bench_shot: voxfuse ComputeShot vs PCL SHOTEstimationOMP, same input and threads; keypoint timings.
  voxfuse_add_executable(bench_shot SOURCES bench_shot.cpp
    DEPS voxfuse::recognition voxfuse::io voxfuse_bench_support benchmark::benchmark ${PCL_LIBRARIES})
  target_include_directories(bench_shot SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
endif()
