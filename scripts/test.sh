#!/usr/bin/env bash
# Builds voxfuse and passes its tests: install deps, Release build, ctest, then an outside project that
# does find_package(voxfuse) against an install prefix.
set -euo pipefail
cd "$(dirname "$0")/.."
# Tests run side by side (ctest -j); idle OpenMP threads must sleep, not spin, or they starve each other.
export OMP_WAIT_POLICY=PASSIVE
bash scripts/install_deps.sh
jobs=$(nproc)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure -j"$jobs"

# The installed package must be usable by an outside CMake project.
rm -rf build/install build/consumer
cmake --install build --prefix build/install >/dev/null
cmake -S test/consumer -B build/consumer -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$PWD/build/install"
cmake --build build/consumer -j"$jobs"
./build/consumer/voxfuse_consumer
