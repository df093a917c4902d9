#!/usr/bin/env python3
"""Build a DEM larger than one machine on Dask: GeoTIFF tiles, their VRT mosaic and an index.

    python3 dem_tiles_dask.py FILE.laz [...] --cell C --tile-cells N --out DIR
                              [--workers 2 [--threads] | --scheduler ADDR]

Without --scheduler a LocalCluster of --workers processes runs here; with it, the same tasks run on that
cluster's workers (which need voxfuse importable and the input files at the same paths). Open DIR/dem.vrt in
GDAL / QGIS as one raster.
"""

import argparse
import sys
import time

import voxfuse.distributed as vd


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("files", nargs="+")
    p.add_argument("--cell", type=float, required=True, help="cell size in the files' horizontal unit")
    p.add_argument("--tile-cells", type=int, default=1024, help="tile edge [cells]")
    p.add_argument("--out", required=True)
    p.add_argument("--class", dest="cls", type=int, default=None, help="keep this ASPRS class only")
    p.add_argument("--epsg", type=int, default=0)
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    p.add_argument("--threads", action="store_true",
                   help="LocalCluster of threads, not processes: starts in a second (the C++ work releases the GIL)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786)")
    args = p.parse_args(argv)

    from distributed import Client, LocalCluster

    cluster = None if args.scheduler else LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                                       processes=not args.threads, dashboard_address=None)
    with Client(args.scheduler or cluster) as client:
        start = time.perf_counter()
        index = vd.dem_tiles(client, args.files, args.cell, args.tile_cells, args.out, classification=args.cls,
                             epsg=args.epsg)
        seconds = time.perf_counter() - start
    if cluster is not None:
        cluster.close()
    cells = sum(t["cells"] for t in index["tiles"])
    print(f"{len(index['tiles'])} tiles, {cells} cells in {seconds:.2f} s; wrote {args.out}/dem.vrt, index.json")
    return 0 if index["tiles"] else 1


if __name__ == "__main__":
    sys.exit(main())
