# bench_stereo: disparity of the Middlebury pairs, voxfuse against OpenCV SGBM (the issue's settings) and BM.
voxfuse_add_executable(bench_stereo SOURCES bench_stereo.cpp
  DEPS voxfuse::stereo voxfuse::io voxfuse_bench_support benchmark::benchmark)
