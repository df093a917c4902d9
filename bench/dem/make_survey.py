#!/usr/bin/env python3
"""Writes a synthetic airborne lidar survey as tiled LAS 1.2 files, for the survey-scale DEM bench.

    PYTHONPATH=build/python python3 bench/dem/make_survey.py --out /tmp/voxfuse_survey --points 50e6 --size 2000

The terrain is the simulator's (sim/src/height_field.cpp, MakeTerrainScene): z = base + sum_k A_k sin(w_k . xy +
phi_k) + sum_j H_j exp(-|xy - c_j|^2 / 2 s_j^2), with the parameter ranges of MakeTerrainScene (3 swells of
18-35 m and 0.25-0.6 m, 2 ripples of 5-9 m and 0.04-0.1 m, hills and hollows of sigma 3-6 m and -0.8..1.2 m).
The simulator has no Python bindings and its scene is a 40 m plot, so this is a NumPy port of that height field
evaluated twice: once scaled by size / 40 in length and height (the landscape: slopes stay those of the sim,
below ~0.3) and once at its own scale (the metre-scale detail a 1 m DEM resolves). Its rocks and wall are left
out: they are single objects of a 40 m plot.

Points: uniform in x, y over each file tile (on the records' 1 mm grid, half-open: [edge, edge + tile)) (the density is points / size^2, ~12.5 per m^2 at 50 M over
2 km x 2 km, an airborne survey's), z = terrain + N(0, noise). Coordinates are UTM-like (easting 500000,
northing 4000000), so they need float64 as a real survey's do. Each file tile (--file-tile metres square) is one
LAS 1.2 file, point format 0, 1 mm scale, written by voxfuse.write_las (atomic). Deterministic for a seed.
Also writes survey.json: the files (row-major from the south-west corner), their tile indices and point counts.
"""

import argparse
import json
import math
import os
import time

import numpy as np

import voxfuse

EASTING, NORTHING = 500000.0, 4000000.0
SCALE = 0.001  # LAS coordinate resolution [m]
SIM_SIZE_M = 40.0  # TerrainSceneConfig.size_m: the plot MakeTerrainScene's parameter ranges are drawn for


def sim_height_field(rng, half):
    """Waves and bumps drawn as MakeTerrainScene draws them for a plot of half-size `half` (metres)."""
    waves = []
    for k in range(5):
        swell = k < 3
        wavelength = rng.uniform(18.0, 35.0) if swell else rng.uniform(5.0, 9.0)
        amplitude = rng.uniform(0.25, 0.6) if swell else rng.uniform(0.04, 0.1)
        heading = rng.uniform(0.0, 2.0 * math.pi)
        waves.append((amplitude, 2.0 * math.pi / wavelength * math.cos(heading),
                      2.0 * math.pi / wavelength * math.sin(heading), rng.uniform(0.0, 2.0 * math.pi)))
    bumps = [(rng.uniform(-0.8, 1.2), rng.uniform(-half, half), rng.uniform(-half, half), rng.uniform(3.0, 6.0))
             for _ in range(4)]
    return waves, bumps


class SurveyTerrain:
    """The landscape (the sim's field scaled by size / 40) plus the detail (the sim's field at its own scale)."""

    def __init__(self, seed, size_m):
        rng = np.random.default_rng(seed)
        s = size_m / SIM_SIZE_M
        waves, bumps = sim_height_field(rng, 0.5 * SIM_SIZE_M)
        # Scaling lengths and heights by s keeps every slope: A s * |w| / s.
        self.waves = [(a * s, kx / s, ky / s, phi) for a, kx, ky, phi in waves]
        self.bumps = [(h * s, cx * s, cy * s, sg * s) for h, cx, cy, sg in bumps]
        detail_waves, detail_bumps = sim_height_field(rng, 0.5 * SIM_SIZE_M)
        self.waves += detail_waves
        # The sim's bumps repeat on its 40 m plot: a hill or hollow of 3-6 m sigma somewhere in every plot.
        self.detail_bumps = detail_bumps

    def height(self, x, y):
        """Height [m] at local x, y [m] (centred on the survey)."""
        z = np.zeros_like(x)
        for a, kx, ky, phi in self.waves:
            z += a * np.sin(kx * x + ky * y + phi)
        for h, cx, cy, sg in self.bumps:
            z += h * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2.0 * sg * sg))
        # Detail bumps, one copy per 40 m plot: the offset to the nearest copy's centre.
        for h, cx, cy, sg in self.detail_bumps:
            dx = np.remainder(x - cx + 0.5 * SIM_SIZE_M, SIM_SIZE_M) - 0.5 * SIM_SIZE_M
            dy = np.remainder(y - cy + 0.5 * SIM_SIZE_M, SIM_SIZE_M) - 0.5 * SIM_SIZE_M
            z += h * np.exp(-(dx * dx + dy * dy) / (2.0 * sg * sg))
        return z

    def describe(self):
        return {"waves_amplitude_kx_ky_phase": self.waves, "bumps_height_cx_cy_sigma": self.bumps,
                "detail_bumps_height_cx_cy_sigma_per_40m": self.detail_bumps}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="output folder (outside the repository, e.g. /tmp/voxfuse_survey)")
    p.add_argument("--points", type=float, default=50e6, help="total points (default 50e6)")
    p.add_argument("--size", type=float, default=2000.0, help="survey edge [m] (square, default 2000)")
    p.add_argument("--file-tile", type=float, default=250.0, help="edge of one LAS file's tile [m] (default 250)")
    p.add_argument("--noise", type=float, default=0.03, help="vertical noise sigma [m] (default 0.03)")
    p.add_argument("--seed", type=int, default=17)
    args = p.parse_args()
    n_side = round(args.size / args.file_tile)
    if n_side < 1 or abs(n_side * args.file_tile - args.size) > 1e-6:
        p.error("--size must be a whole number of --file-tile")
    if args.points < n_side * n_side:
        p.error("--points must give every file at least one point")
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    out = os.path.abspath(args.out)
    if out == repo or out.startswith(repo + os.sep):
        p.error(f"--out {out} lies inside the repository: write the survey elsewhere (e.g. /tmp)")
    os.makedirs(out, exist_ok=True)

    terrain = SurveyTerrain(args.seed, args.size)
    per_file = int(args.points) // (n_side * n_side)
    extra = int(args.points) - per_file * n_side * n_side
    half = 0.5 * args.size
    tile_mm = round(args.file_tile / SCALE)
    files = []
    start = time.perf_counter()
    for j in range(n_side):
        for i in range(n_side):
            k = j * n_side + i
            n = per_file + (1 if k < extra else 0)
            rng = np.random.default_rng([args.seed, k])
            # On the 1 mm grid of the LAS records, in the half-open tile [edge, edge + file_tile) as tiling
            # tools cut surveys: a point on an edge belongs to one file only.
            x = -half + i * args.file_tile + rng.integers(0, tile_mm, n) * SCALE
            y = -half + j * args.file_tile + rng.integers(0, tile_mm, n) * SCALE
            z = terrain.height(x, y) + rng.normal(0.0, args.noise, n)
            pts = np.column_stack([x + EASTING + half, y + NORTHING + half, z])
            name = f"survey_{j:03d}_{i:03d}.las"
            voxfuse.write_las(os.path.join(out, name), pts, scale=SCALE)
            files.append({"file": name, "tile": [i, j], "points": n})
            print(f"\r{k + 1}/{n_side * n_side} files", end="", flush=True)
    seconds = time.perf_counter() - start
    print(f"\n{int(args.points)} points in {len(files)} files, {seconds:.1f} s")
    manifest = {"format": "voxfuse-synthetic-survey 1", "points": int(args.points), "size_m": args.size,
                "file_tile_m": args.file_tile, "files_per_side": n_side, "noise_m": args.noise, "seed": args.seed,
                "min_xy": [EASTING, NORTHING], "files": files, "terrain": terrain.describe(),
                "generate_seconds": seconds}
    tmp = os.path.join(out, "survey.json.tmp")
    with open(tmp, "w") as f:
        json.dump(manifest, f, indent=1)
    os.replace(tmp, os.path.join(out, "survey.json"))


if __name__ == "__main__":
    main()
