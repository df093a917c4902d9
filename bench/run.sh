#!/usr/bin/env bash
# Builds (if needed) and runs every bench_* binary, then prints one table per binary with the ratio of each
# voxfuse row to the matching peer row (same arguments); for bench_fusion, the voxel-throughput table
# (bench/fusion/table.py: depth vs Open3D, lidar vs VDBFusion, points/s, voxel updates/s, bytes per voxel).
#   bench/run.sh [BUILD_DIR]   (default: build-bench beside the source tree)
# Environment: VOXFUSE_BENCH_ONLY=regex picks binaries by name (default all bench_*),
#              VOXFUSE_BENCH_FILTER=regex is passed to --benchmark_filter,
#              VOXFUSE_BENCH_OUT=DIR keeps each binary's JSON output there (DIR/<binary>.json).
# OMP_WAIT_POLICY defaults to PASSIVE: spinning OpenMP threads distort 2-thread runs on a shared machine.
set -euo pipefail
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
src="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$src/../build-bench}"
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release -DVOXFUSE_BUILD_BENCHMARKS=ON -DVOXFUSE_BUILD_TESTS=OFF
fi
only="${VOXFUSE_BENCH_ONLY:-.}"
targets=$(cmake --build "$build" --target help | sed -n 's/^\.\.\. \(bench_[A-Za-z0-9_]*\).*/\1/p' | grep -E "$only" || true)
[[ -n "$targets" ]] && cmake --build "$build" -j"$(nproc)" --target $targets
mapfile -t bins < <(find "$build" -type f -perm -u+x -name 'bench_*' | sort | grep -E "/bench_[^/]*$" | grep -E "$only")
[[ ${#bins[@]} -gt 0 ]] || { echo "no bench_* binaries under $build" >&2; exit 1; }
for bin in "${bins[@]}"; do
  if [[ -n "${VOXFUSE_BENCH_OUT:-}" ]]; then
    mkdir -p "$VOXFUSE_BENCH_OUT"
    json="$VOXFUSE_BENCH_OUT/$(basename "$bin").json"
  else
    json="$(mktemp)"
  fi
  echo "== $(basename "$bin")"
  "$bin" --benchmark_filter="${VOXFUSE_BENCH_FILTER:-.}" --benchmark_format=console \
         --benchmark_out="$json" --benchmark_out_format=json >&2
  if [[ "$(basename "$bin")" == bench_fusion ]]; then
    python3 "$src/bench/fusion/table.py" "$json"
    [[ -n "${VOXFUSE_BENCH_OUT:-}" ]] || rm -f "$json"
    continue
  fi
  python3 - "$json" <<'PY'
import json, re, sys
runs = [b for b in json.load(open(sys.argv[1]))["benchmarks"] if b.get("run_type", "iteration") == "iteration"]
def split(name):  # "BM_Voxfuse_Depth/voxel_mm:10/threads:1/real_time" -> ("Voxfuse_Depth", "voxel_mm:10/threads:1")
    parts = [p for p in name.split("/") if p not in ("real_time", "process_time") and not p.startswith("min_time")]
    return parts[0].replace("BM_", ""), "/".join(parts[1:])
rate_keys = ["frames/s", "scans/s", "points/s", "voxel_updates/s"]
rows, by_key = [], {}
for b in runs:
    fam, args = split(b["name"])
    rate = next((b[k] for k in rate_keys if k in b), None)
    rows.append((fam, args, rate, b))
    by_key[(fam, args)] = rate
def peer_of(fam, args):
    # Peer rows: same arguments, family named after the peer (Open3D_Depth for Voxfuse_Depth) or the
    # threads:0 reference row of the same family.
    for f, a in by_key:
        if f != fam and f.split("_", 1)[-1] == fam.split("_", 1)[-1] and a == args and not f.startswith("Voxfuse"):
            return by_key[(f, a)]
    ref = re.sub(r"threads:\d+", "threads:0", args)
    if ref != args and (fam, ref) in by_key:
        return by_key[(fam, ref)]
    return None
print(f"{'benchmark':<18} {'args':<26} {'rate':>14} {'unit':<10} {'points/s':>12} {'ratio':>7}")
for fam, args, rate, b in rows:
    unit = next((k for k in rate_keys if k in b), "")
    peer = None if fam.startswith(("Open3D", "Peer")) or "threads:0" in args else peer_of(fam, args)
    ratio = f"{rate / peer:7.2f}" if peer and rate else "      -"
    pts = f"{b['points/s'] / 1e6:10.2f} M" if "points/s" in b else ""
    print(f"{fam:<18} {args:<26} {rate:14.2f} {unit:<10} {pts:>12} {ratio}")
PY
  [[ -n "${VOXFUSE_BENCH_OUT:-}" ]] || rm -f "$json"
done
