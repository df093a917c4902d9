# Recognition benchmarks and evaluation programs.
if(TARGET voxfuse_fusion)
  # Not a Google Benchmark: prints the detection accuracy table (per detector: successes, errors, time).
  voxfuse_add_executable(eval_detect_sim SOURCES eval_detect_sim.cpp
    DEPS voxfuse::recognition voxfuse::fusion voxfuse::sim)
  # Keypoint counts, repeatability and match inlier ratios per detector on one fused engine.
  voxfuse_add_executable(diag_keypoints_sim SOURCES diag_keypoints_sim.cpp
    DEPS voxfuse::recognition voxfuse::fusion voxfuse::sim)
endif()

find_package(PCL 1.13 QUIET COMPONENTS common io kdtree search features filters recognition)
if(PCL_FOUND)
  voxfuse_add_executable(bench_detect SOURCES bench_detect.cpp
    DEPS voxfuse::recognition voxfuse::io voxfuse_bench_support benchmark::benchmark ${PCL_LIBRARIES})
  target_include_directories(bench_detect SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
endif()

# bench_shot (recognition A): voxfuse ComputeShot vs PCL SHOTEstimationOMP, same input and threads; keypoint timings.
find_package(PCL 1.13 QUIET COMPONENTS common kdtree search features)
if(PCL_FOUND)
  voxfuse_add_executable(bench_shot SOURCES bench_shot.cpp
    DEPS voxfuse::recognition voxfuse::io voxfuse_bench_support benchmark::benchmark ${PCL_LIBRARIES})
  target_include_directories(bench_shot SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
endif()
if(TARGET voxfuse_fusion)
  # True-match counts and their spread over consistency groups on fused engines.
  voxfuse_add_executable(diag_grouping_sim SOURCES diag_grouping_sim.cpp
    DEPS voxfuse::recognition voxfuse::fusion voxfuse::sim)
endif()
