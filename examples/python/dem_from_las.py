#!/usr/bin/env python3
"""Build a digital elevation map from LAS / LAZ tiles and save a hillshade PNG and a GeoTIFF.

    python3 dem_from_las.py FILE.las [FILE.laz ...] --cell C --out DIR [--class 2] [--epsg CODE]

The first tile sets the map's local origin; every tile's points are fused relative to it in float64, so
survey coordinates of millions of units keep sub-millimetre precision. Writes DIR/dem.tif (band 1 elevation,
band 2 variance), DIR/hillshade.png and DIR/dem.vdb; prints the layers' size and elevation range.
"""

import argparse
import pathlib
import sys

import numpy as np

import voxfuse


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("files", nargs="+", help="LAS or LAZ tiles")
    p.add_argument("--cell", type=float, required=True, help="cell size in the file's horizontal unit")
    p.add_argument("--out", required=True, help="output folder (created)")
    p.add_argument("--class", dest="cls", type=int, default=None, help="keep this ASPRS class only (2 = ground)")
    p.add_argument("--epsg", type=int, default=None, help="CRS of the GeoTIFF (default: from the first tile)")
    args = p.parse_args(argv)

    dem = None
    epsg = args.epsg
    for path in args.files:
        las = voxfuse.read_las(path)
        if dem is None:
            dem = voxfuse.elevation_map_from_las(path, args.cell, classification=args.cls)
            epsg = las.header["epsg"] if epsg is None else epsg
            continue
        points = las.points if args.cls is None else las.points[las.classification == args.cls]
        T = np.eye(4)
        T[:3, 3] = las.origin  # the tile's own origin, added back in double
        dem.integrate(np.ascontiguousarray(points), T)
    if dem is None or len(dem) == 0:
        print("no point fell on the map (check --class)", file=sys.stderr)
        return 1

    layers = dem.layers()
    elevation = layers["elevation"]  # north-up float64, NaN where unobserved
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    dem.write_geotiff(str(out / "dem.tif"), epsg=epsg or 0)
    dem.write_hillshade(str(out / "hillshade.png"))
    dem.save(str(out / "dem.vdb"))
    observed = np.isfinite(elevation)
    print(f"{elevation.shape[1]} x {elevation.shape[0]} cells of {dem.cell_size} {dem.units}, "
          f"{observed.sum()} observed, elevation {np.nanmin(elevation):.2f} .. {np.nanmax(elevation):.2f}; "
          f"top-left corner ({layers['top_left_x']:.2f}, {layers['top_left_y']:.2f}); "
          f"wrote {out}/dem.tif, hillshade.png, dem.vdb")
    return 0


if __name__ == "__main__":
    sys.exit(main())
