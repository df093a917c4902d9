# bench_outliers: fit and score throughput (samples/s) of the three IMU outlier detectors on the EuRoC log.
# eval_outliers: the evaluation table (recall, precision, performance per method and fault kind over seeds).
voxfuse_add_executable(bench_outliers SOURCES bench_outliers.cpp
  DEPS voxfuse::outliers voxfuse::io voxfuse_bench_support benchmark::benchmark)
voxfuse_add_executable(eval_outliers SOURCES eval_outliers.cpp DEPS voxfuse::outliers voxfuse::io voxfuse_bench_support)
