#!/usr/bin/env bash
# Builds voxfuse and passes its tests: install deps, Release build, ctest, then the install test: the installed
# `voxfuse` CLI starts and an outside project does find_package(voxfuse) against the install prefix, for the
# default static libraries and for shared ones (which need the install RUNPATH).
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

# install_test <build dir>: install it, run the installed CLI from outside the build tree, build and run
# test/consumer against the prefix.
install_test() {
  local build=$1 root=$PWD
  local prefix=$root/$build/install
  rm -rf "$prefix" "$build/consumer"
  cmake --install "$build" --prefix "$prefix" >/dev/null
  if ! (cd / && "$prefix/bin/voxfuse" --help >/dev/null); then
    echo "test.sh: the installed $prefix/bin/voxfuse does not start" >&2
    exit 1
  fi
  cmake -S test/consumer -B "$build/consumer" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" "${launcher[@]}"
  cmake --build "$build/consumer" -j"$jobs"
  "./$build/consumer/voxfuse_consumer"
}
install_test build
# Shared libraries: the same compiler commands as the static build (ccache hits), libraries and CLI only.
cmake -S . -B build-shared -DCMAKE_BUILD_TYPE=Release -DBUILD_SHARED_LIBS=ON -DVOXFUSE_BUILD_TESTS=OFF \
  -DVOXFUSE_BUILD_EXAMPLES=OFF "${launcher[@]}"
cmake --build build-shared -j"$jobs"
install_test build-shared
