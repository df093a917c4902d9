#!/usr/bin/env bash
# The test suite again under AddressSanitizer and UndefinedBehaviorSanitizer (cases labelled "slow" skipped).
# -O1 -g1: ASan's recommended level and line tables for its reports, at 2.5x less compile time than -O2 -g.
set -euo pipefail
cd "$(dirname "$0")/.."
# Tests run side by side (ctest -j); idle OpenMP threads must sleep, not spin, or they starve each other.
export OMP_WAIT_POLICY=PASSIVE
bash scripts/install_deps.sh
# ccache keeps compiled objects between runs in its own cache outside the clone (${XDG_CACHE_HOME:-~/.cache}/ccache).
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
flags="-O1 -g1 -DNDEBUG"
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="$flags" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$flags" \
  -DVOXFUSE_SANITIZE=address,undefined "${launcher[@]}" \
  -DVOXFUSE_BUILD_EXAMPLES=OFF -DVOXFUSE_BUILD_CLI=OFF -DVOXFUSE_BUILD_PYTHON=OFF \
  -DVOXFUSE_TEST_MODULES="core;sim;io;fusion;registration;outliers"
cmake --build build-sanitize -j"$(nproc)"
# OpenMP's runtime keeps thread pools alive at exit; leak reports from it are not ours.
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build-sanitize --output-on-failure -j"$(nproc)" -LE slow
