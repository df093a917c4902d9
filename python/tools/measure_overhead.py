#!/usr/bin/env python3
"""Python overhead of the bindings against the C++ calls they wrap, on real data (issue 17: at most 5 %).

    PYTHONPATH=build/python python3 python/tools/measure_overhead.py --cli build/cli/voxfuse --data ../shared/data

Depth: integrate_depth on 640x480 uint16 frames of 7-Scenes (conversion to metres included) against
`voxfuse fuse --json`'s integrate_seconds (IntegrateDepth alone, PNG decoding excluded), same frames, same
threads. Registration: voxfuse.register on the ~70k-point lidar pair against `voxfuse register --lidar --json`'s
seconds (everything after reading the files). Each side: the best of --repeats runs.
"""

import argparse
import json
import pathlib
import subprocess
import tempfile
import time

import numpy as np

import voxfuse


def cli_json(exe, *args):
    out = subprocess.run([exe, *map(str, args), "--json"], capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cli", required=True)
    p.add_argument("--data", required=True)
    p.add_argument("--frames", type=int, default=30)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--threads", type=int, default=0)
    args = p.parse_args()
    data = pathlib.Path(args.data)

    log = voxfuse.read_depth_log(str(data / "sevenscenes_tsdf_fusion"))
    frames = [np.round(log.load_depth(i) * 1000).astype(np.uint16) for i in range(args.frames)]
    poses = [log.frames[i].T_world_camera for i in range(args.frames)]
    py_best = cpp_best = float("inf")
    for _ in range(args.repeats):
        vol = voxfuse.Volume(0.02)
        start = time.perf_counter()
        for depth, T in zip(frames, poses):
            voxfuse.integrate_depth(vol, depth, log.camera.K, T, num_threads=args.threads)
        py_best = min(py_best, time.perf_counter() - start)
        with tempfile.TemporaryDirectory() as tmp:
            r = cli_json(args.cli, "fuse", "--depth-log", data / "sevenscenes_tsdf_fusion", "--max-frames",
                         args.frames, "--threads", args.threads, "--out", tmp)
        cpp_best = min(cpp_best, r["integrate_seconds"])
    print(f"depth 640x480 x {args.frames}: python {py_best / args.frames * 1e3:.2f} ms/frame, "
          f"C++ {cpp_best / args.frames * 1e3:.2f} ms/frame, overhead {100 * (py_best / cpp_best - 1):+.1f} %")

    pair = data / "lidar_pair_fast_gicp"
    source = voxfuse.read_point_cloud(str(pair / "251371071.pcd"))
    target = voxfuse.read_point_cloud(str(pair / "251370668.pcd"))
    lidar = dict(max_correspondence_distance=1.0, final_correspondence_distance=0.1, source_voxel=0.1,
                 min_range=1.5, translation_eps=1e-3, rotation_eps=1e-3, num_threads=args.threads)
    # NumPy arrays as a user holds them (fetched once: each `.points` access copies the cloud out to a new array).
    source_xyz, target_xyz = source.points, target.points
    py_best = cpp_best = float("inf")
    for _ in range(args.repeats):
        start = time.perf_counter()
        voxfuse.register(source_xyz, target_xyz, "plane", **lidar)  # arrays: the copy into C++ included
        py_best = min(py_best, time.perf_counter() - start)
        r = cli_json(args.cli, "register", "--source", pair / "251371071.pcd", "--target", pair / "251370668.pcd",
                     "--lidar", "--threads", args.threads)
        cpp_best = min(cpp_best, r["seconds"])
    print(f"register {len(source)} -> {len(target)} points: python {py_best * 1e3:.1f} ms, "
          f"C++ {cpp_best * 1e3:.1f} ms, overhead {100 * (py_best / cpp_best - 1):+.1f} %")


if __name__ == "__main__":
    main()
