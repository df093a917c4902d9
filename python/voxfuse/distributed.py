"""Maps larger than one machine on Dask: DEM tiles (GeoTIFF + GDAL VRT) and TSDF tiles (.vdb + mesh + index).

DEM (dem_tiles):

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
temporary name and renamed, so a task that Dask retries never leaves a partial file; the temporaries of an
attempt killed mid-write are removed once every task has finished. The client then writes
index.json and dem.vrt (a mosaic GDAL reads as one raster).

Memory per task: the tile's map plus the points of one input file at a time (files are read whole), so the
input should itself be tiled, as surveys are. A task reads only the files whose header box meets its tile (padded
by the header's rounding, not by a cell): on a survey tiled on the DEM's tile grid, its own file and at most the
three whose minimum lies on its far edges.

TSDF (tsdf_tiles): a lidar log (scan files + T_world_sensor poses) fused into tiles of tile_leaves^3 OpenVDB
leaves. A first pass (one task per scan) finds the tiles each scan's returns reach; then each tile's task fuses,
in log order, the returns within a halo of its core box: truncation + 2 voxel diagonals + a voxel, so every ray
that updates a voxel of the core, or of the one-voxel ring around it, is fused. IntegrateScan applies each
leaf's rays in scan order, so those voxels equal the single-volume ones exactly. Each task writes
tsdf_<a>_<b>_<c>.vdb (core plus halo; the index gives the exact core box) and mesh_<a>_<b>_<c>.ply holding
the triangles whose centroid lies in the core box, so the tiles' meshes meet without gaps or overlaps.

TSDF from a depth log (depth_tiles): a 7-Scenes / TUM depth log (voxfuse.read_depth_log) fused into the same
tiles. A first pass (one task per frame) finds the tiles whose region the frame's view frustum, over the
frame's valid depths widened by the truncation, can reach (and, with routing="leaves", the default, keeps those
holding a leaf the frame really updates); then each tile's task fuses those frames, in log
order, with integrate_depth restricted to its core box plus a one-voxel halo (the ring the mesh's cubes on the
core's faces read). A projective update of a voxel depends only on that voxel and the frame, and the C++ box
only drops whole leaves (those not meeting it), so every voxel the tile holds equals the single volume's
exactly: no truncation halo is needed. The outputs and index are those of tsdf_tiles ("frames" in place of
"scans"). Memory per task: the tile's volume plus one depth image.
"""

import json
import math
import os
import re
import struct

import numpy as np

from . import _voxfuse as _vf


def _las_header_box(path):
    """(min xyz, max xyz, scale xyz) from a LAS/LAZ public header block (scale at bytes 131-154, bounds at
    179-226), without reading points."""
    with open(path, "rb") as f:
        head = f.read(227)
    if len(head) < 227 or head[:4] != b"LASF":
        raise _vf.Error(f"{path}: not a LAS/LAZ file (no LASF signature)")
    scale = np.array(struct.unpack_from("<3d", head, 131))
    max_x, min_x, max_y, min_y, max_z, min_z = struct.unpack_from("<6d", head, 179)
    return np.array([min_x, min_y, min_z]), np.array([max_x, max_y, max_z]), scale


def las_bounds(path):
    """(min xyz, max xyz) from a LAS/LAZ header (public header block bytes 179-226), without reading points."""
    lo, hi, _ = _las_header_box(path)
    return lo, hi


def tile_files(files, boxes, origin, cell_size, tile, tile_cells):
    """The files whose points can have a cell in `tile` (a, b): header box [lo, hi] meets the tile's half-open
    extent [x0, x0 + span) widened by a pad. The pad covers a header computed from the unquantised coordinates
    (at most half a scale unit off) and the float64 rounding of the cell key (a few 1e-16 of the coordinates'
    size; 1e-12 of it is taken). A file ending a scale unit short of the tile's near edge is not read; one
    starting exactly on its far edge is (a point there may round into the tile). On a survey cut half-open on the
    tile grid a tile reads its file and at most the 3 starting on its far edges; a cell's width read all 9."""
    a, b = tile
    span = tile_cells * cell_size
    x0, y0 = origin[0] + a * span, origin[1] + b * span
    mine = []
    for f, (blo, bhi, scale) in zip(files, boxes):
        pad = 0.5 * max(abs(scale[0]), abs(scale[1])) + 1e-12 * (np.abs(blo[:2]).max() + np.abs(bhi[:2]).max() + span)
        if blo[0] < x0 + span + pad and bhi[0] >= x0 - pad and blo[1] < y0 + span + pad and bhi[1] >= y0 - pad:
            mine.append(f)
    return mine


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


# The temporary names _write_atomically gives this module's outputs.
_TEMP_NAME = re.compile(r"^(dem_-?\d+_-?\d+\.(tif|vdb)|(tsdf|mesh)_-?\d+_-?\d+_-?\d+\.(vdb|ply)|index\.json|dem\.vrt)"
                        r"\.tmp-\d+-\d+(\.\w+)?$")


def _remove_stale_temporaries(out_dir):
    """Removes the temporaries of tile writes that never finished: a worker killed mid-write (by the nanny's
    memory limit, a lost node) cannot clean up, and its retry writes under another name. Called once every task
    has finished, so none is still being written (a zombie attempt would only fail to rename its copy)."""
    for name in os.listdir(out_dir):
        if _TEMP_NAME.match(name):
            try:
                os.remove(os.path.join(out_dir, name))
            except FileNotFoundError:
                pass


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
    raster = dem.raster(epsg)  # the units from the map: layers() would build every layer for them
    return {"tile": [a, b], "geotiff": name + ".tif", "vdb": name + ".vdb", "cells": len(dem),
            "files_read": len(files),
            "width": int(raster.elevation.shape[1]), "height": int(raster.elevation.shape[0]),
            "top_left_x": raster.top_left_x, "top_left_y": raster.top_left_y,
            "min_elevation": raster.min_elevation, "max_elevation": raster.max_elevation,
            "units": dem.units}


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
    boxes = [_las_header_box(f) for f in files]
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    span = tile_cells * cell_size
    # Tiles overlapping the files' extent (one more on each side for the pad); each reads only its files.
    a_range = range(math.floor((lo[0] - origin[0]) / span) - 1, math.floor((hi[0] - origin[0]) / span) + 2)
    b_range = range(math.floor((lo[1] - origin[1]) / span) - 1, math.floor((hi[1] - origin[1]) / span) + 2)
    futures = []
    for a in a_range:
        for b in b_range:
            mine = tile_files(files, boxes, origin, cell_size, (a, b), tile_cells)
            if mine:
                futures.append(client.submit(_dem_tile, mine, origin, cell_size, (a, b), tile_cells,
                                             os.path.abspath(out_dir), classification, epsg,
                                             key=f"voxfuse-dem-tile-{a}-{b}-{os.path.abspath(out_dir)}", retries=2))
    tiles = [t for t in client.gather(futures) if t is not None]
    _remove_stale_temporaries(out_dir)
    index = {"format": "voxfuse-dem-tiles 1", "cell_size": cell_size, "tile_cells": tile_cells,
             "origin": [float(v) for v in origin], "epsg": epsg, "files": files, "tiles": tiles}
    _write_atomically(os.path.join(out_dir, "index.json"), lambda p: _write_text(p, json.dumps(index, indent=1)))
    if tiles:
        _write_atomically(os.path.join(out_dir, "dem.vrt"), lambda p: _write_text(p, _vrt(index)))
    return index


def _mosaic_extent(index):
    """Top-left corner (x, y) and size in cells (width, height) of the box holding every tile."""
    c = index["cell_size"]
    tiles = index["tiles"]
    x0 = min(t["top_left_x"] for t in tiles)
    y0 = max(t["top_left_y"] for t in tiles)
    width = max(round((t["top_left_x"] - x0) / c) + t["width"] for t in tiles)
    height = max(round((y0 - t["top_left_y"]) / c) + t["height"] for t in tiles)
    return x0, y0, width, height


def _vrt(index):
    """A GDAL VRT mosaic of the tiles: every tile is a SimpleSource placed by its top-left corner."""
    c = index["cell_size"]
    tiles = index["tiles"]
    x0, y0, width, height = _mosaic_extent(index)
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
    x0, y0, width, height = _mosaic_extent(index)
    out = np.full((height, width), -9999.0, np.float32)
    for t in tiles:
        band = _vf.read_geotiff(os.path.join(out_dir, t["geotiff"]))["bands"][0]
        dx, dy = round((t["top_left_x"] - x0) / c), round((y0 - t["top_left_y"]) / c)
        view = out[dy:dy + t["height"], dx:dx + t["width"]]
        view[band != -9999.0] = band[band != -9999.0]
    return out, (x0, y0)


def tsdf_halo(voxel_size, truncation):
    """Routing halo [m]: a return updates voxels within truncation along its ray plus its 8 interpolation voxels
    (within a voxel diagonal); 2 diagonals and a voxel more keep the one-voxel ring around a core exact too."""
    return truncation + 2.0 * math.sqrt(3.0) * voxel_size + voxel_size


def _world(cloud_points, T):
    T = np.asarray(T, float)
    return cloud_points @ T[:3, :3].T + T[:3, 3]


def _in_range(points, min_range, max_range):
    r = np.linalg.norm(points, axis=1)
    # A small margin: the C++ integrator applies the exact limits; routing must only not lose a return.
    return np.isfinite(r) & (r >= min_range * (1 - 1e-9)) & (r <= max_range * (1 + 1e-9))


def _scan_tiles(path, T, voxel_size, tile_voxels, halo, min_range, max_range):
    cloud = _vf.read_point_cloud(path)
    p = cloud.points[_in_range(cloud.points, min_range, max_range)]
    if len(p) == 0:
        return []
    w = _world(p, T)
    span = tile_voxels * voxel_size
    # Core of tile a along an axis: voxels [a N, (a + 1) N), i.e. world [(a N - 1/2) v, ((a + 1) N - 1/2) v).
    lo = np.floor((w + 0.5 * voxel_size - halo) / span).astype(np.int64)
    hi = np.floor((w + 0.5 * voxel_size + halo) / span).astype(np.int64)
    keys = set()
    for dx in range(int((hi - lo)[:, 0].max()) + 1):
        for dy in range(int((hi - lo)[:, 1].max()) + 1):
            for dz in range(int((hi - lo)[:, 2].max()) + 1):
                k = lo + [dx, dy, dz]
                ok = np.all(k <= hi, axis=1)
                keys.update(map(tuple, np.unique(k[ok], axis=0).tolist()))
    return sorted(keys)


def _core_box(tile, tile_voxels, voxel_size):
    t = np.asarray(tile, float)
    return (t * tile_voxels - 0.5) * voxel_size, ((t + 1) * tile_voxels - 0.5) * voxel_size


def _write_tsdf_tile(vol, tile, tile_voxels, lo, hi, out_dir):
    """Writes a tile's volume and its core's mesh (each atomically); returns the tile's index entry."""
    name = "_".join(str(int(k)) for k in tile)
    _write_atomically(os.path.join(out_dir, f"tsdf_{name}.vdb"), vol.save)
    vertices, triangles = _vf.extract_mesh(vol)
    vertices, triangles = core_triangles(vertices, triangles, lo, hi)
    _write_atomically(os.path.join(out_dir, f"mesh_{name}.ply"), lambda p: _vf.write_mesh(p, vertices, triangles))
    ijk, _, _ = vol.voxels()
    core = np.all((ijk >= np.asarray(tile) * tile_voxels) & (ijk < (np.asarray(tile) + 1) * tile_voxels), axis=1)
    return {"tile": [int(k) for k in tile], "vdb": f"tsdf_{name}.vdb", "mesh": f"mesh_{name}.ply",
            "core_index_min": [int(k) * tile_voxels for k in tile],
            "core_index_max": [(int(k) + 1) * tile_voxels - 1 for k in tile],
            "voxels": int(vol.active_voxel_count), "core_voxels": int(core.sum()), "triangles": int(len(triangles))}


def _tsdf_tile(tile, scans, voxel_size, truncation, tile_voxels, halo, min_range, max_range, out_dir):
    vol = _vf.Volume(voxel_size, truncation)
    lo, hi = _core_box(tile, tile_voxels, voxel_size)
    for path, T in scans:
        cloud = _vf.read_point_cloud(path)
        w = _world(cloud.points, T)
        keep = np.all((w >= lo - halo) & (w < hi + halo), axis=1)
        if keep.any():
            _vf.integrate_scan(vol, np.ascontiguousarray(cloud.points[keep]), T, min_range=min_range,
                               max_range=max_range)
    if vol.active_voxel_count == 0:
        return None
    return _write_tsdf_tile(vol, tile, tile_voxels, lo, hi, out_dir)


def core_triangles(vertices, triangles, lo, hi):
    """The triangles whose centroid lies in the half-open box [lo, hi), with their vertices re-indexed."""
    if len(triangles) == 0:
        return vertices[:0], triangles
    centroid = vertices[triangles].mean(axis=1)
    keep = np.all((centroid >= lo) & (centroid < hi), axis=1)
    used, inverse = np.unique(triangles[keep], return_inverse=True)
    return np.ascontiguousarray(vertices[used]), inverse.reshape(-1, 3).astype(np.int32)


def tsdf_tiles(client, scan_paths, poses, voxel_size, truncation, tile_leaves, out_dir, min_range=0.5,
               max_range=100.0):
    """Fuses a lidar log into TSDF tiles on the Dask `client`; returns the index dict (also out_dir/index.json).

    scan_paths: scan files (.pcd, .ply, .bin, .las; points in the sensor frame); poses: (N, 4, 4) T_world_sensor;
    tile_leaves: tile edge in 8^3 leaves (the core is tile_leaves * 8 voxels on each axis, leaf aligned).
    """
    poses = np.asarray(poses, float)
    if len(scan_paths) == 0 or poses.shape != (len(scan_paths), 4, 4):
        raise ValueError("tsdf_tiles: give one 4x4 pose per scan (and at least one scan)")
    if tile_leaves < 1:
        raise ValueError("tsdf_tiles: tile_leaves must be >= 1")
    out_dir = os.path.abspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    scan_paths = [os.path.abspath(p) for p in scan_paths]
    tile_voxels = 8 * tile_leaves
    halo = tsdf_halo(voxel_size, truncation)
    touched = client.gather([client.submit(_scan_tiles, p, T, voxel_size, tile_voxels, halo, min_range, max_range,
                                           key=f"voxfuse-scan-tiles-{k}-{out_dir}", retries=2)
                             for k, (p, T) in enumerate(zip(scan_paths, poses))])
    by_tile = {}
    for k, keys in enumerate(touched):  # in log order, so each tile fuses its scans in log order
        for key in keys:
            by_tile.setdefault(key, []).append((scan_paths[k], poses[k]))
    futures = [client.submit(_tsdf_tile, key, scans, voxel_size, truncation, tile_voxels, halo, min_range,
                             max_range, out_dir, key=f"voxfuse-tsdf-tile-{'-'.join(map(str, key))}-{out_dir}",
                             retries=2)
               for key, scans in sorted(by_tile.items())]
    tiles = [t for t in client.gather(futures) if t is not None]
    _remove_stale_temporaries(out_dir)
    index = {"format": "voxfuse-tsdf-tiles 1", "voxel_size": voxel_size, "truncation": truncation,
             "tile_leaves": tile_leaves, "halo_m": halo, "scans": scan_paths, "tiles": tiles}
    _write_atomically(os.path.join(out_dir, "index.json"), lambda p: _write_text(p, json.dumps(index, indent=1)))
    return index


def depth_halo(voxel_size):
    """Halo [m] of a depth tile beyond its core box: one voxel, the ring the marching cubes on the core's faces
    read. The TSDF itself needs none: a projective update depends only on the voxel and the frame."""
    return voxel_size


def _region_box(tile, tile_voxels, voxel_size):
    """The box handed to integrate_depth: voxel centres tN - 1 .. (t + 1)N (the core and its one-voxel ring),
    bounded half way to the next centres so that rounding cannot move a centre in or out."""
    t = np.asarray(tile, float)
    return (t * tile_voxels - 1.5) * voxel_size, ((t + 1) * tile_voxels + 0.5) * voxel_size


def _region_leaves(tile, tile_leaves, voxel_size):
    """Voxel-centre bounding box [m] of the leaves meeting _region_box (the ring's leaves included): every leaf
    the tile's volume can hold lies in it."""
    t = np.asarray(tile, float)
    leaf = 8 * voxel_size
    return (t * tile_leaves - 1) * leaf, ((t + 1) * tile_leaves) * leaf + 7 * voxel_size


def _frustum(K, width, height, T, z_near, z_far):
    """The 8 world corners and 6 inward world half-spaces (n, k: n . x + k >= 0) of the view frustum over
    pixels [-0.51, width - 0.49] x [-0.51, height - 0.49] (as CollectDepthLeaves pads them) and depths
    [z_near, z_far] along the optical axis."""
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    a, b = (-0.51 - cx) / fx, (width - 0.49 - cx) / fx
    c, e = (-0.51 - cy) / fy, (height - 0.49 - cy) / fy
    R, t = T[:3, :3], T[:3, 3]
    corners = np.array([[x * z, y * z, z] for z in (z_near, z_far) for x in (a, b) for y in (c, e)]) @ R.T + t
    planes = []
    for n_cam, k_cam in (([1, 0, -a], 0.0), ([-1, 0, b], 0.0), ([0, 1, -c], 0.0), ([0, -1, e], 0.0),
                         ([0, 0, 1], -z_near), ([0, 0, -1], z_far)):
        n = R @ np.asarray(n_cam, float)
        scale = np.linalg.norm(n)
        planes.append((n / scale, (k_cam - n @ t) / scale))  # unit normal: k in metres
    return corners, planes


def _leaf_tiles(leaves, tile_leaves):
    """The tiles whose region (leaf indices tL - 1 .. (t + 1)L per axis) holds any of `leaves` (M, 3)."""
    L = tile_leaves
    lo, hi = -((L - leaves) // L), (leaves + 1) // L  # ceil((l - L) / L), floor((l + 1) / L)
    keys = set()
    for d in np.ndindex(*(int(v) + 1 for v in (hi - lo).max(axis=0))):
        k = lo + np.array(d)
        ok = np.all(k <= hi, axis=1)
        keys.update(map(tuple, np.unique(k[ok], axis=0).tolist()))
    return keys


def _frame_tiles(depth_path, depth_scale, K, T, voxel_size, truncation, tile_leaves, min_depth, max_depth,
                 space_carving, weighting="constant", routing="frustum"):
    """The tiles whose region (_region_leaves) the frame can update: it meets the frustum's bounding box grown
    by a leaf and each of its 6 half-spaces (each with a voxel of slack). CollectDepthLeaves visits only leaves
    that meet the bounding box of a pixel tile's slab (within a leaf) and each of its half-spaces, and those lie
    inside the whole image's, so no frame that reaches a tile is left out; one that does not costs only time."""
    depth = _vf.read_depth_png(depth_path, depth_scale)
    # Validity as the C++ kernel tests it, in float32.
    valid = (depth >= np.float32(min_depth)) & (depth <= np.float32(max_depth))
    if not valid.any():
        return []
    lo, hi = float(depth[valid].min()), float(depth[valid].max())
    z_near = min(lo - truncation, min_depth) if space_carving else lo - truncation
    z_near, z_far = max(z_near, 1e-4) - 1e-4, hi + truncation + 1e-4
    corners, planes = _frustum(K, depth.shape[1], depth.shape[0], T, z_near, z_far)
    leaf = 8 * voxel_size
    f_lo, f_hi = corners.min(axis=0) - leaf - voxel_size, corners.max(axis=0) + leaf + voxel_size
    span = tile_leaves * leaf
    # Tiles whose region (leaf indices tL - 1 .. (t + 1)L) can meet [f_lo, f_hi]; then the exact tests.
    t_lo = np.floor((f_lo - 7 * voxel_size) / span).astype(int)
    t_hi = np.floor(f_hi / span + 1.0 / tile_leaves).astype(int)
    keys = []
    for i in range(t_lo[0], t_hi[0] + 1):
        for j in range(t_lo[1], t_hi[1] + 1):
            for k in range(t_lo[2], t_hi[2] + 1):
                r_lo, r_hi = _region_leaves((i, j, k), tile_leaves, voxel_size)
                if np.any(r_hi < f_lo) or np.any(r_lo > f_hi):
                    continue
                centre, half = 0.5 * (r_lo + r_hi), 0.5 * (r_hi - r_lo)
                # The box meets n . x + k >= 0 when its best corner does.
                if all(n @ centre + np.abs(n) @ half + kk >= -voxel_size for n, kk in planes):
                    keys.append((i, j, k))
    if routing == "leaves" and keys:
        # Exact: the frame fused alone, unbounded, into a scratch volume holds exactly the leaves it updates;
        # a leaf it leaves empty gets no update under a box either (same leaf, same kernel).
        scratch = _vf.Volume(voxel_size, truncation)
        _vf.integrate_depth(scratch, depth, K, T, min_depth=min_depth, max_depth=max_depth, weighting=weighting,
                            space_carving=space_carving, num_threads=1)
        if scratch.active_voxel_count == 0:
            return []
        ijk, _, _ = scratch.voxels()
        reached = _leaf_tiles(np.unique(ijk // 8, axis=0), tile_leaves)
        keys = [k for k in keys if k in reached]
    return keys


def _depth_tile(tile, frames, depth_scale, K, voxel_size, truncation, tile_voxels, min_depth, max_depth,
                weighting, space_carving, out_dir):
    vol = _vf.Volume(voxel_size, truncation)
    box_lo, box_hi = _region_box(tile, tile_voxels, voxel_size)
    box = np.array([box_lo, box_hi])
    for path, T in frames:
        _vf.integrate_depth(vol, _vf.read_depth_png(path, depth_scale), K, T, min_depth=min_depth,
                            max_depth=max_depth, weighting=weighting, space_carving=space_carving, box=box)
    if vol.active_voxel_count == 0:
        return None
    lo, hi = _core_box(tile, tile_voxels, voxel_size)
    return dict(_write_tsdf_tile(vol, tile, tile_voxels, lo, hi, out_dir), frames_fused=len(frames))


def depth_tiles(client, log_dir, voxel_size, truncation, tile_leaves, out_dir, frames=None, min_depth=0.1,
                max_depth=5.0, weighting="constant", space_carving=False, routing="leaves"):
    """Fuses a depth log (7-Scenes or TUM folder, voxfuse.read_depth_log) into TSDF tiles on the Dask `client`;
    returns the index dict (also out_dir/index.json), in tsdf_tiles' format.

    voxel_size, truncation [m]; tile_leaves: tile edge in 8^3 leaves (core tile_leaves * 8 voxels a side);
    frames: indices of the log's frames to fuse, in that order (default all); frames without a pose are skipped
    (listed as "frames_without_pose"). min_depth, max_depth [m], weighting, space_carving: as integrate_depth.
    routing: "frustum" sends a frame to every tile its view frustum (over its valid depths +- truncation) meets;
    "leaves" (default) then keeps the tiles whose region holds a leaf the frame updates, found by fusing the
    frame alone into a scratch volume in the routing task (~3 ms a 640x480 frame at 2 cm): frustum routing sends
    most frames to tiles whose free space they cross without updating anything, and each such tile-frame costs a
    PNG decode. Both give the same tiles.
    The tiles' core voxels equal those of one Volume fused with integrate_depth over the same frames.
    """
    if routing not in ("frustum", "leaves"):
        raise ValueError(f"depth_tiles: routing must be 'frustum' or 'leaves', got {routing!r}")
    if not (voxel_size > 0) or not (truncation > 0):
        raise ValueError("depth_tiles: voxel_size and truncation must be positive")
    if tile_leaves < 1:
        raise ValueError("depth_tiles: tile_leaves must be >= 1")
    log = _vf.read_depth_log(log_dir)
    chosen = range(len(log)) if frames is None else [int(f) for f in frames]
    if len(chosen) == 0:
        raise ValueError(f"depth_tiles: no frames to fuse in {log_dir}")
    for f in chosen:
        if not 0 <= f < len(log):
            raise ValueError(f"depth_tiles: frame {f} is not in {log_dir} ({len(log)} frames)")
    out_dir = os.path.abspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    K = np.asarray(log.camera.K, float)
    posed = [(f, log.frames[f].depth_path, np.asarray(log.frames[f].T_world_camera, float))
             for f in chosen if log.frames[f].T_world_camera is not None]
    unposed = [f for f in chosen if log.frames[f].T_world_camera is None]
    tile_voxels = 8 * tile_leaves
    touched = client.gather([client.submit(_frame_tiles, path, log.depth_scale, K, T, voxel_size, truncation,
                                           tile_leaves, min_depth, max_depth, space_carving, weighting, routing,
                                           key=f"voxfuse-frame-tiles-{n}-{out_dir}", retries=2)
                             for n, (_, path, T) in enumerate(posed)])
    by_tile = {}
    for (_, path, T), keys in zip(posed, touched):  # in log order, so each tile fuses its frames in log order
        for key in keys:
            by_tile.setdefault(key, []).append((path, T))
    futures = [client.submit(_depth_tile, key, fr, log.depth_scale, K, voxel_size, truncation, tile_voxels,
                             min_depth, max_depth, weighting, space_carving, out_dir,
                             key=f"voxfuse-depth-tile-{'-'.join(map(str, key))}-{out_dir}", retries=2)
               for key, fr in sorted(by_tile.items())]
    tiles = [t for t in client.gather(futures) if t is not None]
    _remove_stale_temporaries(out_dir)
    index = {"format": "voxfuse-tsdf-tiles 1", "voxel_size": voxel_size, "truncation": truncation,
             "tile_leaves": tile_leaves, "halo_m": depth_halo(voxel_size), "routing": routing,
             "log_dir": os.path.abspath(log_dir),
             "frames": [path for _, path, _ in posed], "frame_indices": [f for f, _, _ in posed],
             "frames_without_pose": unposed, "tiles": tiles}
    _write_atomically(os.path.join(out_dir, "index.json"), lambda p: _write_text(p, json.dumps(index, indent=1)))
    return index
