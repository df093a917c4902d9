#!/usr/bin/env python3
"""A stereo pipeline's dem.tif against a KITTI clip's ground truth: KITTI's cameras ride 1.65 m above the road
(Geiger et al., IJRR 2013), so the road under each ground-truth camera centre should lie 1.65 m below it.

    PYTHONPATH=build/python python3 bench/stereo/dem_vs_road.py OUT_DIR CLIP/poses.txt

Prints, per frame whose camera centre lies over the DEM, the median of the cells within 1 m of it minus
(camera height - 1.65 m). The DEM's frame is the first left camera's with z = up = -y: DEM (x, y, z) = camera
(x, z, -y).
"""

import sys

import numpy as np

import voxfuse

CAMERA_HEIGHT_M = 1.65
RADIUS_M = 1.0


def main():
    out_dir, poses_file = sys.argv[1], sys.argv[2]
    dem = voxfuse.read_geotiff(out_dir + "/dem.tif")
    z = dem["bands"][0]
    z = np.where(z == dem["nodata"], np.nan, z)
    size = dem["pixel_size_x"]
    cols = dem["top_left_x"] + (np.arange(z.shape[1]) + 0.5) * size
    rows = dem["top_left_y"] - (np.arange(z.shape[0]) + 0.5) * size
    X, Y = np.meshgrid(cols, rows)
    errors = []
    for k, T in enumerate(np.loadtxt(poses_file).reshape(-1, 3, 4)):
        cx, cy, cz = T[:, 3]
        near = (np.hypot(X - cx, Y - cz) < RADIUS_M) & np.isfinite(z)
        if near.sum() < 20:
            continue
        e = np.median(z[near]) - (-cy - CAMERA_HEIGHT_M)
        errors.append(e)
        print(f"frame {k:2d}  {cz:5.1f} m ahead  road - (camera - {CAMERA_HEIGHT_M} m) = {e:+.3f} m  ({near.sum()} cells)")
    errors = np.array(errors)
    print(f"median {np.median(errors):+.3f} m, largest |error| {np.abs(errors).max():.3f} m over {len(errors)} frames")


if __name__ == "__main__":
    main()
