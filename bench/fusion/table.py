#!/usr/bin/env python3
"""The voxel-throughput table from bench_fusion's Google Benchmark JSON output (standard library only).
usage: table.py BENCH_JSON... [--markdown]   (several files: their rows are merged, later ones win)

One table per workload: Depth (voxfuse vs Open3D VoxelBlockGrid, same thread count), LidarPair and
LidarTerrain (voxfuse vs VDBFusion, which is serial: every voxfuse row is compared with VDBFusion's 1-thread
row). Rates are wall clock (points/s = measurements integrated per second; updates/s = voxel running-average
updates per second); B/vox = the integrator's memory / its active voxels after the last frame.
ratio wall = peer real time / voxfuse real time (> 1: voxfuse faster); ratio CPU = the same with the process CPU
time of all threads (what a loaded machine still measures fairly; at 2 threads it charges voxfuse both cores).
"""
import json
import re
import sys

WORKLOADS = [("Depth", "Open3D"), ("LidarPair", "VDBFusion"), ("LidarTerrain", "VDBFusion")]
SERIAL_PEERS = {"VDBFusion"}


def load(path):
    rows = {}
    for b in json.load(open(path))["benchmarks"]:
        if b.get("run_type", "iteration") != "iteration" or b.get("error_occurred"):
            continue
        m = re.match(r"BM_([A-Za-z0-9]+)_([A-Za-z0-9]+)/voxel_mm:(\d+)/threads:(\d+)", b["name"])
        if m:
            rows[(m.group(1), m.group(2), int(m.group(3)), int(m.group(4)))] = b
    return rows


def mega(b, key):
    return f"{b[key] / 1e6:.2f}" if b and key in b else "-"


def fmt(b, key, spec):
    return format(b[key], spec) if b and key in b else "-"


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    markdown = "--markdown" in sys.argv[1:]
    rows = {}
    for path in (a for a in sys.argv[1:] if a != "--markdown"):
        rows.update(load(path))
    header = ["voxel", "thr", "voxfuse Mpts/s", "Mupd/s", "B/vox", "active",
              "PEER Mpts/s", "Mupd/s", "B/vox", "active", "ratio wall", "ratio CPU"]
    for workload, peer in WORKLOADS:
        keys = sorted({(v, t) for (lib, w, v, t) in rows if w == workload})
        if not keys:
            continue
        print(f"\n{workload}: voxfuse vs {peer}" + (" (1 thread)" if peer in SERIAL_PEERS else ""))
        head = [h.replace("PEER", peer) for h in header]
        table = []
        for v, t in keys:
            ours = rows.get(("Voxfuse", workload, v, t))
            theirs = rows.get((peer, workload, v, 1 if peer in SERIAL_PEERS else t))
            if ours is None and peer in SERIAL_PEERS and t != 1:
                continue
            ratio_wall = ratio_cpu = "-"
            if ours and theirs:
                ratio_wall = f"{theirs['real_time'] / ours['real_time']:.2f}x"
                ratio_cpu = f"{theirs['cpu_time'] / ours['cpu_time']:.2f}x"
            table.append([f"{v / 10:g} cm", str(t), mega(ours, "points/s"), mega(ours, "voxel_updates/s"),
                          fmt(ours, "bytes/voxel", ".1f"), fmt(ours, "active_voxels", ".0f"),
                          mega(theirs, "points/s"), mega(theirs, "voxel_updates/s"),
                          fmt(theirs, "bytes/voxel", ".1f"), fmt(theirs, "active_voxels", ".0f"),
                          ratio_wall, ratio_cpu])
        if markdown:
            print("| " + " | ".join(head) + " |")
            print("|" + "|".join("---:" for _ in head) + "|")
            for r in table:
                print("| " + " | ".join(r) + " |")
        else:
            widths = [max(len(h), *(len(r[i]) for r in table)) for i, h in enumerate(head)]
            print("  ".join(h.rjust(w) for h, w in zip(head, widths)))
            for r in table:
                print("  ".join(c.rjust(w) for c, w in zip(r, widths)))


if __name__ == "__main__":
    main()
