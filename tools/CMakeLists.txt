# Tuning and diagnostic programs: they measure voxfuse against the simulator's truth to choose defaults
# (bench/ holds the benchmarks against peers). Built with -DVOXFUSE_BUILD_TOOLS=ON; never installed.
add_subdirectory(recognition)
