#!/usr/bin/env bash
# Builds voxfuse and passes its tests: install deps, Release build, ctest, then the install test: the installed
# `voxfuse` CLI starts from outside the build tree (its RUNPATH finds the installed shared libraries) and an
# outside project does find_package(voxfuse) against the install prefix.
set -euo pipefail
cd "$(dirname "$0")/.."
# Tests run side by side (ctest -j); idle OpenMP threads must sleep, not spin, or they starve each other.
export OMP_WAIT_POLICY=PASSIVE
bash scripts/install_deps.sh
jobs=$(nproc)
# ccache keeps compiled objects between runs in its own cache outside the clone (${XDG_CACHE_HOME:-~/.cache}/ccache).
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${launcher[@]}"
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure -j"$jobs"

# The installed package: its CLI starts from outside the build tree, and an outside CMake project uses it.
prefix=$PWD/build/install
rm -rf "$prefix" build/consumer
cmake --install build --prefix "$prefix" >/dev/null
if ! (cd / && "$prefix/bin/voxfuse" --help >/dev/null); then
  echo "test.sh: the installed $prefix/bin/voxfuse does not start" >&2
  exit 1
fi
# The installed Python package imports from outside the build tree too (its RUNPATH finds the installed libraries).
pydir=$prefix/$(sed -n 's/^VOXFUSE_PYTHON_INSTALL_DIR:STRING=//p' build/CMakeCache.txt)
python=$(sed -n 's/^Python3_EXECUTABLE:FILEPATH=//p' build/CMakeCache.txt)
if [ -d "$pydir/voxfuse" ] && ! (cd / && PYTHONPATH="$pydir" "$python" -c 'import voxfuse'); then
  echo "test.sh: the installed Python package in $pydir does not import" >&2
  exit 1
fi
cmake -S test/consumer -B build/consumer -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" "${launcher[@]}"
cmake --build build/consumer -j"$jobs"
./build/consumer/voxfuse_consumer
