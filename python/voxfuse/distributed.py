"""Elevation maps larger than one machine on Dask: one DEM tile per task, GeoTIFF tiles plus a GDAL VRT mosaic.

    from distributed import Client, LocalCluster
    import voxfuse.distributed as vd
    with Client(LocalCluster(n_workers=2, threads_per_worker=1)) as client:
        index = vd.dem_tiles(client, ["a.laz", "b.laz"], cell_size=1.0, tile_cells=1024, out_dir="dem")

The map is cut into square tiles of tile_cells x tile_cells cells on one global grid (one origin for every
tile). Each task reads the LAS/LAZ files whose header bounds overlap its tile, keeps the points whose cell lies
in the tile (the same floor((p + t) / c) the C++ integrator computes, so every point lands in exactly one tile),
fuses them in file order with the C++ engine and writes dem_<a>_<b>.tif (band 1 elevation, band 2 variance)
and dem_<a>_<b>.vdb (lossless layers). A cell depends only on its own points, in their order, so the tiles
equal the single-machine DEM of the same files cell for cell and need no halo. Outputs are written under a
temporary name and renamed, so a task that Dask retries never leaves a partial file. The client then writes
index.json and dem.vrt (a mosaic GDAL reads as one raster).

Memory per task: the tile's map plus the points of one input file at a time (files are read whole), so the
input should itself be tiled, as surveys are.
"""

import json
import math
import os
import struct

import numpy as np

from . import _voxfuse as _vf


def las_bounds(path):
    """(min xyz, max xyz) from a LAS/LAZ header (public header block bytes 179-226), without reading points."""
    with open(path, "rb") as f:
        head = f.read(227)
    if len(head) < 227 or head[:4] != b"LASF":
        raise _vf.Error(f"{path}: not a LAS/LAZ file (no LASF signature)")
    max_x, min_x, max_y, min_y, max_z, min_z = struct.unpack_from("<6d", head, 179)
    return np.array([min_x, min_y, min_z]), np.array([max_x, max_y, max_z])


def grid_origin(files, cell_size):
    """The global origin of a tiling: the files' minimum snapped down to the cell size in x, y, a metre in z."""
    lo = np.min([las_bounds(f)[0] for f in files], axis=0)
    return np.array([math.floor(lo[0] / cell_size) * cell_size, math.floor(lo[1] / cell_size) * cell_size,
                     math.floor(lo[2])])


def _cell_keys(las, origin, cell_size):
    # As IntegrateCloud: local = R p + (t - origin) with R = I, then floor(local * (1 / cell)).
    t = las.origin - origin
    inv = 1.0 / cell_size
    local = las.points + t
    return np.floor(local[:, 0] * inv), np.floor(local[:, 1] * inv)


def _write_atomically(path, write):
    tmp = f"{path}.tmp-{os.getpid()}-{id(write)}{os.path.splitext(path)[1]}"
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _write_text(path, text):
    with open(path, "w") as f:
        f.write(text)


def _dem_tile(files, origin, cell_size, tile, tile_cells, out_dir, classification, epsg):
    a, b = tile
    i0, j0 = a * tile_cells, b * tile_cells
    dem = _vf.ElevationMap(cell_size, origin)
    for path in files:
        las = _vf.read_las(path)
        fi, fj = _cell_keys(las, origin, cell_size)
        keep = (fi >= i0) & (fi < i0 + tile_cells) & (fj >= j0) & (fj < j0 + tile_cells)
        if classification is not None:
            keep &= las.classification == classification
        if not keep.any():
            continue
        T = np.eye(4)
        T[:3, 3] = las.origin
        dem.integrate(np.ascontiguousarray(las.points[keep]), T)
    if len(dem) == 0:
        return None
    name = f"dem_{a}_{b}"
    _write_atomically(os.path.join(out_dir, name + ".tif"), lambda p: dem.write_geotiff(p, epsg))
    _write_atomically(os.path.join(out_dir, name + ".vdb"), dem.save)
    layers = dem.layers()
    raster = dem.raster(epsg)
    return {"tile": [a, b], "geotiff": name + ".tif", "vdb": name + ".vdb", "cells": len(dem),
            "width": int(raster.elevation.shape[1]), "height": int(raster.elevation.shape[0]),
            "top_left_x": raster.top_left_x, "top_left_y": raster.top_left_y,
            "min_elevation": raster.min_elevation, "max_elevation": raster.max_elevation,
            "units": layers["units"]}


def dem_tiles(client, files, cell_size, tile_cells, out_dir, classification=None, epsg=0, origin=None):
    """Builds the DEM of `files` as tiles on the Dask `client` (a distributed.Client); returns the index dict.

    cell_size: cell edge in the files' horizontal unit; tile_cells: tile edge in cells; origin: the global grid
    origin (default grid_origin(files, cell_size)); classification: keep one ASPRS class (2 = ground).
    Writes out_dir/dem_<a>_<b>.tif and .vdb per non-empty tile, out_dir/index.json and out_dir/dem.vrt.
    """
    files = [os.path.abspath(f) for f in files]
    if not files:
        raise ValueError("dem_tiles: no input files")
    if not (cell_size > 0) or tile_cells < 1:
        raise ValueError("dem_tiles: cell_size must be positive and tile_cells >= 1")
    os.makedirs(out_dir, exist_ok=True)
    origin = grid_origin(files, cell_size) if origin is None else np.asarray(origin, float)
    bounds = [las_bounds(f) for f in files]
    lo = np.min([b[0] for b in bounds], axis=0)
    hi = np.max([b[1] for b in bounds], axis=0)
    span = tile_cells * cell_size
    # Tiles overlapping the files' extent; a file goes to a tile when its header box, widened by a cell for the
    # header's rounding, overlaps the tile.
    a_range = range(math.floor((lo[0] - origin[0]) / span) - 1, math.floor((hi[0] - origin[0]) / span) + 1)
    b_range = range(math.floor((lo[1] - origin[1]) / span) - 1, math.floor((hi[1] - origin[1]) / span) + 1)
    futures = []
    for a in a_range:
        for b in b_range:
            x0, y0 = origin[0] + a * span - cell_size, origin[1] + b * span - cell_size
            x1, y1 = x0 + span + 2 * cell_size, y0 + span + 2 * cell_size
            mine = [f for f, (blo, bhi) in zip(files, bounds)
                    if blo[0] <= x1 and bhi[0] >= x0 and blo[1] <= y1 and bhi[1] >= y0]
            if mine:
                futures.append(client.submit(_dem_tile, mine, origin, cell_size, (a, b), tile_cells,
                                             os.path.abspath(out_dir), classification, epsg,
                                             key=f"voxfuse-dem-tile-{a}-{b}-{os.path.abspath(out_dir)}", retries=2))
    tiles = [t for t in client.gather(futures) if t is not None]
    index = {"format": "voxfuse-dem-tiles 1", "cell_size": cell_size, "tile_cells": tile_cells,
             "origin": [float(v) for v in origin], "epsg": epsg, "files": files, "tiles": tiles}
    _write_atomically(os.path.join(out_dir, "index.json"), lambda p: _write_text(p, json.dumps(index, indent=1)))
    if tiles:
        _write_atomically(os.path.join(out_dir, "dem.vrt"), lambda p: _write_text(p, _vrt(index)))
    return index


def _vrt(index):
    """A GDAL VRT mosaic of the tiles: every tile is a SimpleSource placed by its top-left corner."""
    c = index["cell_size"]
    tiles = index["tiles"]
    x0 = min(t["top_left_x"] for t in tiles)
    y0 = max(t["top_left_y"] for t in tiles)
    width = max(round((t["top_left_x"] - x0) / c) + t["width"] for t in tiles)
    height = max(round((y0 - t["top_left_y"]) / c) + t["height"] for t in tiles)
    srs = f"  <SRS>EPSG:{index['epsg']}</SRS>\n" if index["epsg"] else ""
    out = [f'<VRTDataset rasterXSize="{width}" rasterYSize="{height}">\n{srs}'
           f"  <GeoTransform>{x0!r}, {c!r}, 0, {y0!r}, 0, {-c!r}</GeoTransform>\n"]
    for band, name in ((1, "elevation"), (2, "variance")):
        out.append(f'  <VRTRasterBand dataType="Float32" band="{band}">\n    <Description>{name}</Description>\n'
                   "    <NoDataValue>-9999</NoDataValue>\n")
        for t in tiles:
            dx, dy = round((t["top_left_x"] - x0) / c), round((y0 - t["top_left_y"]) / c)
            out.append(f'    <SimpleSource>\n      <SourceFilename relativeToVRT="1">{t["geotiff"]}</SourceFilename>\n'
                       f"      <SourceBand>{band}</SourceBand>\n"
                       f'      <SrcRect xOff="0" yOff="0" xSize="{t["width"]}" ySize="{t["height"]}"/>\n'
                       f'      <DstRect xOff="{dx}" yOff="{dy}" xSize="{t["width"]}" ySize="{t["height"]}"/>\n'
                       "    </SimpleSource>\n")
        out.append("  </VRTRasterBand>\n")
    out.append("</VRTDataset>\n")
    return "".join(out)


def mosaic(index, out_dir):
    """The tiles' elevation band assembled into one north-up float32 array (nodata -9999) and its top-left
    corner (x, y): what dem.vrt shows, without GDAL."""
    c = index["cell_size"]
    tiles = index["tiles"]
    x0 = min(t["top_left_x"] for t in tiles)
    y0 = max(t["top_left_y"] for t in tiles)
    width = max(round((t["top_left_x"] - x0) / c) + t["width"] for t in tiles)
    height = max(round((y0 - t["top_left_y"]) / c) + t["height"] for t in tiles)
    out = np.full((height, width), -9999.0, np.float32)
    for t in tiles:
        band = _vf.read_geotiff(os.path.join(out_dir, t["geotiff"]))["bands"][0]
        dx, dy = round((t["top_left_x"] - x0) / c), round((y0 - t["top_left_y"]) / c)
        view = out[dy:dy + t["height"], dx:dx + t["width"]]
        view[band != -9999.0] = band[band != -9999.0]
    return out, (x0, y0)
