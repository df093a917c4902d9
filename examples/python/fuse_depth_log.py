#!/usr/bin/env python3
"""Fuse a 7-Scenes or TUM depth log into a TSDF map, save its mesh and a shaded preview, optionally show it.

    python3 fuse_depth_log.py LOG_DIR OUT_DIR [--voxel 0.02] [--max-frames N] [--stride K] [--show]

Writes OUT_DIR/map.vdb, mesh.ply and preview.png (the map raycast from the last fused camera pose).
--show opens the mesh in a matplotlib window when matplotlib is installed.
"""

import argparse
import pathlib
import sys
import time

import numpy as np

import voxfuse


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("log_dir")
    p.add_argument("out_dir")
    p.add_argument("--voxel", type=float, default=0.02, help="voxel size [m] (truncation: 3 voxels)")
    p.add_argument("--max-frames", type=int, default=0, help="fuse at most this many frames (0 = all)")
    p.add_argument("--stride", type=int, default=1, help="use every K-th frame")
    p.add_argument("--max-depth", type=float, default=5.0, help="depth camera range [m]")
    p.add_argument("--show", action="store_true", help="show the mesh (needs matplotlib)")
    args = p.parse_args(argv)

    log = voxfuse.read_depth_log(args.log_dir)
    volume = voxfuse.Volume(args.voxel)
    frames = [i for i in range(0, len(log), args.stride) if log.frames[i].T_world_camera is not None]
    if args.max_frames > 0:
        frames = frames[: args.max_frames]
    start = time.perf_counter()
    for i in frames:
        voxfuse.integrate_depth(volume, log.load_depth(i), log.camera, log.frames[i].T_world_camera,
                                max_depth=args.max_depth)
    seconds = time.perf_counter() - start
    vertices, triangles = voxfuse.extract_mesh(volume)

    out = pathlib.Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    voxfuse.save(volume, str(out / "map.vdb"))
    voxfuse.write_mesh(str(out / "mesh.ply"), vertices, triangles)
    T_last = log.frames[frames[-1]].T_world_camera
    depth, normals = voxfuse.raycast(volume, log.camera, T_last, max_depth=args.max_depth)
    voxfuse.write_png(str(out / "preview.png"), voxfuse.shade_normals(depth, normals))
    print(f"{len(frames)} frames in {seconds:.2f} s -> {volume.active_voxel_count} voxels, "
          f"{len(triangles)} triangles; wrote {out}/map.vdb, mesh.ply, preview.png")

    if args.show:
        try:
            import matplotlib.pyplot as plt
        except ImportError:
            print("--show needs matplotlib (apt install python3-matplotlib); see preview.png", file=sys.stderr)
            return 0
        ax = plt.figure().add_subplot(projection="3d")
        keep = triangles[:: max(1, len(triangles) // 50000)]  # matplotlib is slow beyond ~50k faces
        ax.plot_trisurf(vertices[:, 0], vertices[:, 1], vertices[:, 2], triangles=keep, linewidth=0)
        ax.set_box_aspect(np.ptp(vertices, axis=0))
        plt.show()
    return 0


if __name__ == "__main__":
    sys.exit(main())
