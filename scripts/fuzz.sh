#!/usr/bin/env bash
# Fuzzes every reader for SECONDS each (default 60) with libFuzzer, under ASan + UBSan, in its own clang build
# (build-fuzz/: only the fuzz targets and the libraries they link, core, io and stereo, all with libFuzzer's coverage,
# fuzz/CMakeLists.txt). Seeds: fuzz/corpus/<target>/ plus, when present, the real files of $VOXFUSE_DATA_DIR
# (default ../shared/data). The growing corpus stays in build-fuzz/fuzz/corpus/<target>; a crash, a leak, a hang
# (> 10 s per input) or memory use over 1 GB leaves its input in build-fuzz/fuzz/findings/ and fails the run. Each
# finding becomes a fix, a file under test/io/fuzz_regressions/<target>/ (read by the normal suite) and a seed in
# fuzz/corpus/<target>/. CI runs this for 15 s per target (.ci/run). FUZZ_TARGETS="las pcd" runs only those targets,
# FUZZ_JOBS=N runs N side by side (default: one per core).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
export OMP_WAIT_POLICY=PASSIVE
bash scripts/install_deps.sh
build=build-fuzz
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
# -O1 -g1: ASan's recommended level and line tables for its reports.
flags="-O1 -g1 -DNDEBUG"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="$flags" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$flags" "${launcher[@]}" \
  -DVOXFUSE_SANITIZE=address,undefined -DVOXFUSE_BUILD_FUZZERS=ON -DVOXFUSE_BUILD_TESTS=OFF \
  -DVOXFUSE_BUILD_EXAMPLES=OFF -DVOXFUSE_BUILD_CLI=OFF -DVOXFUSE_BUILD_PYTHON=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" --target fuzzers
# TBB's concurrent_hash_map (inside OpenVDB's accessor registry) casts a sentinel pointer: clang's alignment
# check flags it in TBB's header, not in voxfuse (fuzz/ubsan.supp).
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:suppressions=$PWD/fuzz/ubsan.supp
data=${VOXFUSE_DATA_DIR:-$PWD/../shared/data}
# Leaks count: libFuzzer checks every input that finds new coverage (the check at exit only repeats that, slowly:
# it scans the whole heap of a long run).
export ASAN_OPTIONS=detect_leaks=1:leak_check_at_exit=0:abort_on_error=1:allocator_may_return_null=1

# Real files that seed a target, by target name (globs under $data; missing ones are skipped).
real_seeds() {
  case $1 in
    las) echo "$data"/laz_las_pairs/*.las "$data"/aerial_lidar_las/simple.las ;;
    laz) echo "$data"/laz_las_pairs/*.laz ;;
    pcd) echo "$data"/pcl_object_recognition/*.pcd ;;
    imu_csv) echo "$data"/euroc_v101_stereo_imu/mav0/imu0/data.csv ;;
    trajectory) echo "$data"/lidar_pair_fast_gicp/relative.txt ;;
    euroc_calib) echo "$data"/euroc_v101_stereo_imu/mav0/cam*/sensor.yaml ;;
    kitti_calib) echo "$data"/stereo_vo_kitti0*/calib.txt ;;
  esac
}

findings=$build/fuzz/findings
mkdir -p "$findings"
failed=()
run_one() {
  local target=$1 name=${1#fuzz_}
  local corpus=$build/fuzz/corpus/$name seeds=$build/fuzz/seeds/$name
  # A fresh seed folder: it holds symlinks to the real data, which a copy onto the same name would write through.
  rm -rf "$seeds"
  mkdir -p "$corpus" "$seeds"
  cp -f fuzz/corpus/"$name"/* "$seeds"/ 2>/dev/null || true
  for f in $(real_seeds "$name"); do
    if [ -f "$f" ] && [ "$(stat -c %s "$f")" -le 1048576 ]; then ln -sf "$f" "$seeds/"; fi
  done
  if "$build/fuzz/$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=1024 -max_len=65536 \
      -artifact_prefix="$findings/$name-" -print_final_stats=1 "$corpus" "$seeds" > "$build/fuzz/$name.log" 2>&1; then
    echo "fuzz: $name ok ($(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$build/fuzz/$name.log" | grep -o '[0-9]*$') runs)"
  else
    echo "fuzz: $name FAILED; log $build/fuzz/$name.log:" >&2
    grep -E 'ERROR|SUMMARY|Test unit written|terminate|what\(\)' "$build/fuzz/$name.log" | head -20 >&2
    return 1
  fi
}
if [ -n "${FUZZ_TARGETS:-}" ]; then
  targets=$(for n in $FUZZ_TARGETS; do echo "fuzz_${n#fuzz_}"; done)
else
  targets=$(cd "$build/fuzz" && ls fuzz_* | grep -v '\.log$' || true)
fi
jobs=${FUZZ_JOBS:-$(nproc)}
pids=()
names=()
for t in $targets; do
  run_one "$t" &
  pids+=($!)
  names+=("$t")
  if [ ${#pids[@]} -ge "$jobs" ]; then
    if ! wait "${pids[0]}"; then failed+=("${names[0]}"); fi
    pids=("${pids[@]:1}")
    names=("${names[@]:1}")
  fi
done
for i in "${!pids[@]}"; do
  if ! wait "${pids[$i]}"; then failed+=("${names[$i]}"); fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: findings in ${failed[*]} (inputs in $findings)" >&2
  exit 1
fi
echo "fuzz: $(echo $targets | wc -w) targets, ${seconds} s each, no findings"
