voxfuse_add_executable(bench_dem SOURCES bench_dem.cpp
  DEPS voxfuse::fusion voxfuse::sim voxfuse_bench_support benchmark::benchmark)
