#!/usr/bin/env python3
"""Survey-scale voxfuse.distributed: throughput, 1 -> 2 worker scaling and peak memory per worker (issue 17.5).

    export PYTHONPATH=build/python OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS=1
    python3 bench/dem/make_survey.py --out /tmp/voxfuse_survey --points 50e6 --size 2000
    python3 bench/dem/survey_scale.py --survey /tmp/voxfuse_survey --pairlog /tmp/pairlog --out /tmp/voxfuse_scale

DEM: vd.dem_tiles over the survey's LAS files on a fresh dask LocalCluster (worker processes, 1 thread each) of
1 and then 2 workers, for the south-west quarter of the survey (a quarter of the files and points, same
density) and for the whole survey. A fresh cluster per run, so a worker's ru_maxrss is the peak of that run
alone; "growth" is that peak less the worker's RSS once voxfuse is imported (before the first tile). With the
DEM tile equal to the file tile, the peak is set by one tile and the files it reads, so it must be the same for
the quarter and the whole survey.

TSDF: vd.tsdf_tiles over a KITTI lidar log (e.g. /tmp/pairlog from /work/shared/tools/pcd_pair_to_kitti.py),
1 and 2 workers, scans and points per second.

Depth log (--depth-log, e.g. /work/shared/data/sevenscenes_tsdf_fusion; --subsets none to skip the DEM):
vd.depth_tiles over every frame, 1 and 2 workers, frames per second; first the single volume in this process
(integrate_depth, one thread) as the baseline, whose voxel count the tiles' cores must add up to.

    python3 bench/dem/survey_scale.py --depth-log /work/shared/data/sevenscenes_tsdf_fusion --subsets none \
        --depth-voxel 0.02 --depth-tile-leaves 16 --out /tmp/voxfuse_depth_scale

Timings are wall clock of the whole call (routing, every tile, index and VRT), cluster start-up excluded.
Writes results.json in --out and prints a Markdown table.
"""

import argparse
import json
import os
import resource
import shutil
import time

import numpy as np

OMP_ENV = {"OMP_NUM_THREADS": "1", "OMP_WAIT_POLICY": "PASSIVE"}
os.environ.update(OMP_ENV)  # before any worker is spawned: workers inherit it (and before voxfuse's OpenMP starts)

import distributed  # noqa: E402

import voxfuse  # noqa: E402
import voxfuse.distributed as vd  # noqa: E402


def _worker_memory():
    """In a worker: (current RSS, peak RSS) in bytes of this process (Linux ru_maxrss is in KiB) and its CPU
    seconds (user + system, all threads)."""
    import psutil

    usage = resource.getrusage(resource.RUSAGE_SELF)
    return psutil.Process().memory_info().rss, usage.ru_maxrss * 1024, usage.ru_utime + usage.ru_stime


def _warm_up():
    import voxfuse.distributed  # noqa: F401  (the module and its C++ extension, as a tile task imports them)

    return os.getpid()


def with_cluster(n_workers, job):
    """Runs job(client) on a fresh LocalCluster; returns (job's result, seconds, per-worker memory dicts)."""
    with distributed.LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        client.wait_for_workers(n_workers)
        client.run(_warm_up)
        base = client.run(_worker_memory)
        start = time.perf_counter()
        result = job(client)
        seconds = time.perf_counter() - start
        after = client.run(_worker_memory)
    workers = [{"base_rss_mb": base[w][0] / 2**20, "peak_rss_mb": after[w][1] / 2**20,
                "growth_mb": (after[w][1] - base[w][0]) / 2**20, "cpu_s": after[w][2] - base[w][2]}
               for w in sorted(after)]
    return result, seconds, workers


def run_dem(files, points, n_workers, out_dir, cell, tile_cells):
    shutil.rmtree(out_dir, ignore_errors=True)
    index, seconds, workers = with_cluster(
        n_workers, lambda client: vd.dem_tiles(client, files, cell, tile_cells, out_dir))
    leftovers = [f for f in os.listdir(out_dir) if ".tmp-" in f]
    if leftovers:
        raise RuntimeError(f"temporary files left in {out_dir}: {leftovers[:3]}")
    return {"job": "dem", "files": len(files), "points": points, "workers": n_workers, "seconds": seconds,
            "points_per_s": points / seconds, "points_per_cpu_s": points / sum(w["cpu_s"] for w in workers),
            "tiles": len(index["tiles"]), "files_read": sum(t.get("files_read", 0) for t in index["tiles"]),
            "cells": sum(t["cells"] for t in index["tiles"]), "load_average": os.getloadavg()[0],
            "worker_memory": workers}


def run_tsdf(log, n_workers, out_dir, voxel, truncation, leaves, min_range):
    shutil.rmtree(out_dir, ignore_errors=True)
    paths, poses = log["scan_paths"], log["T_world_velo"]
    points = sum(len(voxfuse.read_point_cloud(p).points) for p in paths)
    index, seconds, workers = with_cluster(
        n_workers, lambda client: vd.tsdf_tiles(client, paths, poses, voxel, truncation, leaves, out_dir,
                                                min_range=min_range))
    return {"job": "tsdf", "scans": len(paths), "points": points, "workers": n_workers, "seconds": seconds,
            "points_per_s": points / seconds, "points_per_cpu_s": points / sum(w["cpu_s"] for w in workers),
            "scans_per_s": len(paths) / seconds, "tiles": len(index["tiles"]),
            "voxels": sum(t["voxels"] for t in index["tiles"]), "load_average": os.getloadavg()[0],
            "worker_memory": workers}


def run_depth_single(log_dir, voxel, truncation):
    """The baseline: one Volume over every frame in this process (OMP_NUM_THREADS=1), PNG reads included."""
    log = voxfuse.read_depth_log(log_dir)
    vol = voxfuse.Volume(voxel, truncation)
    before, start = resource.getrusage(resource.RUSAGE_SELF), time.perf_counter()
    frames = [f for f in log.frames if f.T_world_camera is not None]
    for f in frames:
        voxfuse.integrate_depth(vol, voxfuse.read_depth_png(f.depth_path, log.depth_scale), log.camera.K,
                                f.T_world_camera)
    seconds = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_SELF)
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    return {"job": "depth-single", "frames": len(frames), "workers": 0, "seconds": seconds, "points": len(frames),
            "frames_per_s": len(frames) / seconds, "points_per_cpu_s": len(frames) / cpu, "tiles": 1,
            "voxels": vol.active_voxel_count, "memory_mb": vol.memory_bytes / 2**20,
            "load_average": os.getloadavg()[0],
            "worker_memory": [{"base_rss_mb": 0.0, "peak_rss_mb": after.ru_maxrss / 1024, "growth_mb": 0.0,
                               "cpu_s": cpu}]}


def run_depth(log_dir, n_workers, out_dir, voxel, truncation, leaves, single_voxels, routing):
    shutil.rmtree(out_dir, ignore_errors=True)
    index, seconds, workers = with_cluster(
        n_workers, lambda client: vd.depth_tiles(client, log_dir, voxel, truncation, leaves, out_dir,
                                                 routing=routing))
    frames = len(index["frames"])
    core = sum(t["core_voxels"] for t in index["tiles"])
    if single_voxels is not None and core != single_voxels:
        raise RuntimeError(f"tiles' cores hold {core} voxels, the single volume {single_voxels}")
    return {"job": "depth", "frames": frames, "points": frames, "workers": n_workers, "seconds": seconds,
            "frames_per_s": frames / seconds, "points_per_cpu_s": frames / sum(w["cpu_s"] for w in workers),
            "routing": routing, "tiles": len(index["tiles"]),
            "frames_fused": sum(t["frames_fused"] for t in index["tiles"]),
            "voxels": sum(t["voxels"] for t in index["tiles"]), "core_voxels": core,
            "load_average": os.getloadavg()[0], "worker_memory": workers}


def table(results):
    rows = ["| job | input | workers | wall [s] | throughput | speed-up | per worker CPU s | pts / CPU s | "
            "peak RSS / worker [MB] | growth [MB] | load avg |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    one = {}
    for r in results:
        what = (r["job"], r["points"])
        if r["workers"] == 1:
            one[what] = r["seconds"]
        speedup = f"{one[what] / r['seconds']:.2f}x" if what in one else "-"
        peak = " / ".join(f"{w['peak_rss_mb']:.0f}" for w in r["worker_memory"])
        growth = " / ".join(f"{w['growth_mb']:.0f}" for w in r["worker_memory"])
        per_cpu = f"{r['points_per_cpu_s'] / 1e6:.2f} M"
        if r["job"] == "dem":
            inp = f"{r['points'] / 1e6:.1f} M pts, {r['files']} LAS, {r['tiles']} tiles ({r['files_read']} reads)"
            rate = f"{r['points_per_s'] / 1e6:.2f} M pts/s"
        elif r["job"].startswith("depth"):
            inp = (f"{r['frames']} depth frames, single volume" if r["job"] == "depth-single" else
                   f"{r['frames']} depth frames, {r['tiles']} tiles ({r['frames_fused']} tile-frames, "
                   f"{r.get('routing', 'frustum')} routing)")
            rate = f"{r['frames_per_s']:.2f} frames/s"
            per_cpu = f"{r['points_per_cpu_s']:.2f} frames"
        else:
            inp = f"{r['scans']} scans ({r['points'] / 1e6:.2f} M pts), {r['tiles']} tiles"
            rate = f"{r['scans_per_s']:.2f} scans/s ({r['points_per_s'] / 1e6:.2f} M pts/s)"
        cpu = " / ".join(f"{w['cpu_s']:.0f}" for w in r["worker_memory"])
        rows.append(f"| {r['job']} | {inp} | {r['workers']} | {r['seconds']:.1f} | {rate} | {speedup} | {cpu} | "
                    f"{per_cpu} | {peak} | {growth} | {r['load_average']:.1f} |")
    return "\n".join(rows)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--survey", help="folder written by make_survey.py (needed for the DEM subsets)")
    p.add_argument("--out", required=True, help="scratch folder for the tiles (outside the repository)")
    p.add_argument("--cell", type=float, default=1.0, help="DEM cell [m] (default 1)")
    p.add_argument("--tile-cells", type=int, default=0, help="DEM tile edge in cells (default: the file tile)")
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    p.add_argument("--subsets", nargs="+", choices=["quarter", "full", "none"], default=["quarter", "full"],
                   help="the survey's south-west quarter and/or all of it (default both)")
    p.add_argument("--pairlog", help="KITTI lidar log for the TSDF path (skipped when not given)")
    p.add_argument("--voxel", type=float, default=0.25)
    p.add_argument("--truncation", type=float, default=0.75)
    p.add_argument("--tile-leaves", type=int, default=8)
    p.add_argument("--min-range", type=float, default=1.5)
    p.add_argument("--depth-log", help="7-Scenes / TUM depth log for the depth-tile path (skipped when not given)")
    p.add_argument("--depth-voxel", type=float, default=0.02)
    p.add_argument("--depth-truncation", type=float, default=0.0, help="default 3 voxels")
    p.add_argument("--depth-tile-leaves", type=int, default=16)
    p.add_argument("--depth-routing", choices=["leaves", "frustum"], default="leaves")
    args = p.parse_args()

    subsets, tile_cells = [], 0
    if args.subsets != ["none"]:
        if not args.survey:
            p.error("--survey is needed for the DEM subsets (or give --subsets none)")
        manifest = json.load(open(os.path.join(args.survey, "survey.json")))
        tile_cells = args.tile_cells or round(manifest["file_tile_m"] / args.cell)
        n_side = manifest["files_per_side"]
        if "quarter" in args.subsets and n_side >= 2:
            subsets.append([f for f in manifest["files"] if max(f["tile"]) < n_side // 2])
        if "full" in args.subsets:
            subsets.append(manifest["files"])
    results = []
    for files in subsets:
        paths = [os.path.join(args.survey, f["file"]) for f in files]
        points = sum(f["points"] for f in files)
        for n in args.workers:
            r = run_dem(paths, points, n, os.path.join(args.out, f"dem_{len(files)}_{n}"), args.cell, tile_cells)
            results.append(r)
            print(json.dumps(r), flush=True)
    if args.pairlog:
        log = voxfuse.read_kitti_log(args.pairlog)
        for n in args.workers:
            r = run_tsdf(log, n, os.path.join(args.out, f"tsdf_{n}"), args.voxel, args.truncation, args.tile_leaves,
                         args.min_range)
            results.append(r)
            print(json.dumps(r), flush=True)
    if args.depth_log:
        trunc = args.depth_truncation or 3 * args.depth_voxel
        single = run_depth_single(args.depth_log, args.depth_voxel, trunc)
        results.append(single)
        print(json.dumps(single), flush=True)
        for n in args.workers:
            r = run_depth(args.depth_log, n, os.path.join(args.out, f"depth_{n}"), args.depth_voxel, trunc,
                          args.depth_tile_leaves, single["voxels"], args.depth_routing)
            results.append(r)
            print(json.dumps(r), flush=True)
    meta = {"cell_m": args.cell, "tile_cells": tile_cells, "depth_voxel_m": args.depth_voxel,
            "depth_tile_leaves": args.depth_tile_leaves, "depth_routing": args.depth_routing, "survey": args.survey,
            "cpu_count": os.cpu_count(),
            "load_average_at_end": os.getloadavg(), "omp": OMP_ENV, "dask": distributed.__version__,
            "numpy": np.__version__}
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump({"meta": meta, "results": results}, f, indent=1)
    print(table(results))


if __name__ == "__main__":
    main()
