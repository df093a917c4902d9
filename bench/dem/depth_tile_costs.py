#!/usr/bin/env python3
"""Where a depth tile's CPU goes (bench/dem/RESULTS.md, depth section), in one process, no Dask:

    PYTHONPATH=build/python OMP_NUM_THREADS=1 python3 bench/dem/depth_tile_costs.py \\
        /work/shared/data/sevenscenes_tsdf_fusion --voxel 0.02 --tile-leaves 8 --every 5

Per frame: read_depth_png, and integrate_depth unbounded; then the frames routed to each tile as depth_tiles
routes them, each fused with the tile's box: CPU ms per tile-frame, and how many tile-frames update no voxel.
"""

import argparse
import time

import numpy as np

import voxfuse
import voxfuse.distributed as vd


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("log_dir")
    p.add_argument("--voxel", type=float, default=0.02)
    p.add_argument("--tile-leaves", type=int, default=8)
    p.add_argument("--every", type=int, default=5, help="use every n-th frame")
    p.add_argument("--routing", choices=["frustum", "leaves"], default="frustum")
    args = p.parse_args()
    voxel, trunc = args.voxel, 3 * args.voxel
    log = voxfuse.read_depth_log(args.log_dir)
    K = np.asarray(log.camera.K)
    frames = [f for f in log.frames[::args.every] if f.T_world_camera is not None]
    t = time.process_time()
    images = [voxfuse.read_depth_png(f.depth_path, log.depth_scale) for f in frames]
    read = (time.process_time() - t) / len(frames)
    vol = voxfuse.Volume(voxel, trunc)
    t = time.process_time()
    for d, f in zip(images, frames):
        voxfuse.integrate_depth(vol, d, K, f.T_world_camera)
    full = (time.process_time() - t) / len(frames)
    by_tile = {}
    for d, f in zip(images, frames):
        for key in vd._frame_tiles(f.depth_path, log.depth_scale, K, np.asarray(f.T_world_camera), voxel, trunc,
                                   args.tile_leaves, 0.1, 5.0, False, routing=args.routing):
            by_tile.setdefault(key, []).append((d, f.T_world_camera))
    n = sum(len(v) for v in by_tile.values())
    empty, held = 0, 0
    t = time.process_time()
    for key, routed in by_tile.items():
        tile = voxfuse.Volume(voxel, trunc)
        box = np.array(vd._region_box(key, 8 * args.tile_leaves, voxel))
        for d, T in routed:
            empty += voxfuse.integrate_depth(tile, d, K, T, box=box).voxel_updates == 0
        held += tile.active_voxel_count > 0
    boxed = (time.process_time() - t) / n
    print(f"{len(frames)} frames: read_depth_png {read * 1e3:.2f} ms, integrate_depth unbounded {full * 1e3:.2f} ms "
          f"a frame; {len(by_tile)} tiles routed ({held} hold voxels), {n} tile-frames "
          f"({n / len(frames):.1f} a frame), box-restricted integrate_depth {boxed * 1e3:.2f} ms a tile-frame, "
          f"{empty} tile-frames update no voxel")


if __name__ == "__main__":
    main()
