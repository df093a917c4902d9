#!/usr/bin/env bash
# Runs the main job end to end on the built-in engine scene: install deps, build the CLI, `voxfuse demo`.
# Extra arguments go to `voxfuse demo` (e.g. --json, --out DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target voxfuse
./build/cli/voxfuse demo "$@"
