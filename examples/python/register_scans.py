#!/usr/bin/env python3
"""Register two scans (PCD, PLY, KITTI .bin, LAS) and print T_target_source.

    python3 register_scans.py SOURCE TARGET [--method plane|point|global] [--lidar] [--init T.txt]
                              [--reference T_ref.txt] [--out T.txt]

--lidar uses the settings of `voxfuse register --lidar` (0.1 m voxels, ego returns within 1.5 m dropped,
1 m -> 0.1 m correspondence distances). --reference prints the error against a known relative pose.
"""

import argparse
import sys
import time

import numpy as np

import voxfuse

LIDAR = dict(max_correspondence_distance=1.0, final_correspondence_distance=0.1, source_voxel=0.1, min_range=1.5,
             translation_eps=1e-3, rotation_eps=1e-3)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("source")
    p.add_argument("target")
    p.add_argument("--method", default="plane", choices=["plane", "point", "global"])
    p.add_argument("--lidar", action="store_true", help="vehicle lidar settings")
    p.add_argument("--resolution", type=float, default=0.01, help="global: working resolution [m]")
    p.add_argument("--init", help="initial T_target_source (4x4 text matrix)")
    p.add_argument("--reference", help="known T_target_source (4x4 text matrix) to compare against")
    p.add_argument("--out", help="write the estimate here (4x4 text matrix)")
    args = p.parse_args(argv)

    source = voxfuse.read_point_cloud(args.source)
    target = voxfuse.read_point_cloud(args.target)
    T_init = voxfuse.read_pose_matrix(args.init) if args.init else None
    options = dict(LIDAR) if args.lidar else {}
    start = time.perf_counter()
    T, info = voxfuse.register(source, target, args.method, T_init=T_init, resolution=args.resolution, **options)
    seconds = time.perf_counter() - start
    np.set_printoptions(precision=6, suppress=True)
    print(f"T_target_source ({len(source)} -> {len(target)} points, {info.iterations} iterations, "
          f"{'converged' if info.converged else 'NOT converged'}, rmse {info.rmse:.4f} m, {seconds:.2f} s):")
    print(T)
    if args.reference:
        T_ref = voxfuse.read_pose_matrix(args.reference)
        dR = T_ref[:3, :3].T @ T[:3, :3]
        angle = np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1)))
        print(f"error against {args.reference}: {np.linalg.norm(T[:3, 3] - T_ref[:3, 3]) * 100:.2f} cm, "
              f"{angle:.3f} deg")
    if args.out:
        voxfuse.write_pose_matrix(args.out, T)
    return 0 if info.converged else 1


if __name__ == "__main__":
    sys.exit(main())
