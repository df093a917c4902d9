"""voxfuse.distributed: the tiled DEM on a 2-worker Dask LocalCluster equals the single-machine DEM cell for cell."""

import json
import shutil
import subprocess

import numpy as np
import pytest

import voxfuse
from conftest import data_path

distributed = pytest.importorskip("distributed")
import voxfuse.distributed as vd  # noqa: E402

CELL = 0.5
TILE = 24  # 12 m tiles over the 60 m x 40 m patch: 5 x 4 tiles, seams through dense ground


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """The real LAS 1.4 tile split into two files (even and odd points), as two overlapping survey strips."""
    las = voxfuse.read_las(str(data_path("aerial_lidar_las/file_with_both_wkt_and_geotiff_vlrs.las")))
    d = tmp_path_factory.mktemp("strips")
    files = []
    for k in range(2):
        path = d / f"strip{k}.las"
        voxfuse.write_las(str(path), las.xyz[k::2], scale=0.001)
        files.append(str(path))
    return files


@pytest.fixture(scope="module")
def client():
    # Threads, not processes, to keep the test fast: the C++ calls release the GIL, so the 2 workers run at once.
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        with distributed.Client(c) as cl:
            yield cl


def reference(files, origin, cell=CELL):
    dem = voxfuse.ElevationMap(cell, origin)
    for path in files:
        las = voxfuse.read_las(path)
        T = np.eye(4)
        T[:3, 3] = las.origin
        dem.integrate(las.points, T)
    return dem


def test_tiled_dem_equals_single_machine(inputs, client, tmp_path):
    index = vd.dem_tiles(client, inputs, CELL, TILE, str(tmp_path))
    assert len(index["tiles"]) >= 12  # several seams in both directions
    on_disk = json.loads((tmp_path / "index.json").read_text())
    assert on_disk["tiles"] == index["tiles"]
    ref = reference(inputs, index["origin"])
    assert sum(t["cells"] for t in index["tiles"]) == len(ref)  # every cell in exactly one tile
    layers = ref.layers()
    mosaic, (x0, y0) = vd.mosaic(index, str(tmp_path))
    assert (x0, y0) == (layers["top_left_x"], layers["top_left_y"])
    expect = np.where(layers["count"] > 0, layers["elevation"], -9999.0).astype(np.float32)
    assert np.array_equal(mosaic, expect)  # cell for cell, seams included
    # Each tile's lossless .vdb holds exactly the reference's cells of that tile.
    t = index["tiles"][0]
    tile_map = voxfuse.ElevationMap.load(str(tmp_path / t["vdb"]))
    cells, ref_cells = tile_map.cells(), ref.cells()
    ref_key = {(i, j): q for q, (i, j) in enumerate(zip(ref_cells["i"], ref_cells["j"]))}
    for q in range(len(tile_map)):
        r = ref_key[(cells["i"][q], cells["j"][q])]
        assert cells["mean"][q] == ref_cells["mean"][r] and cells["count"][q] == ref_cells["count"][r]
    assert not list(tmp_path.glob("*.tmp-*"))  # no temporary left behind


def test_vrt_reads_as_one_raster_in_gdal(inputs, client, tmp_path):
    if shutil.which("gdal_translate") is None:
        pytest.skip("gdal_translate (gdal-bin) not installed")
    index = vd.dem_tiles(client, inputs, CELL, TILE, str(tmp_path))
    subprocess.run(["gdal_translate", "-q", str(tmp_path / "dem.vrt"), str(tmp_path / "mosaic.tif")], check=True)
    tif = voxfuse.read_geotiff(str(tmp_path / "mosaic.tif"))
    mosaic, (x0, y0) = vd.mosaic(index, str(tmp_path))
    assert np.array_equal(tif["bands"][0], mosaic)
    assert tif["geotransform"][0] == x0 and tif["geotransform"][3] == y0


def test_tiles_read_only_the_files_meeting_them(client, tmp_path):
    # Three files cut half-open on a 10 m grid (as survey tiling tools cut them), the third with a point exactly
    # on its far edge (x = 20.000, cell 20: the next tile's). A tile must read only the files that can put a point
    # in it; a pad of a whole cell made every tile read its neighbours' files too (9 reads a tile in a survey).
    rng = np.random.default_rng(5)
    e0, n0 = 500000.0, 4000000.0
    def strip(x0, y0, extra=()):
        xy = np.array([x0, y0]) + rng.integers(0, 10000, (400, 2)) * 0.001
        pts = np.column_stack([xy + [e0, n0], rng.normal(100.0, 0.5, len(xy))])
        return np.vstack([pts, *extra])
    clouds = [strip(0, 0), strip(10, 0), strip(10, 10, [[e0 + 20.0, n0 + 15.0, 100.0]])]
    files = []
    for k, pts in enumerate(clouds):
        files.append(str(tmp_path / f"f{k}.las"))
        voxfuse.write_las(files[-1], pts, scale=0.001)
    origin = np.array([e0, n0, 90.0])
    boxes = [vd._las_header_box(f) for f in files]
    expect = {(0, 0): [files[0]], (1, 0): [files[1]], (1, 1): [files[2]], (2, 1): [files[2]], (0, 1): [],
              (2, 0): [], (-1, 0): []}
    for tile, mine in expect.items():
        assert vd.tile_files(files, boxes, origin, 1.0, tile, 10) == mine, tile
    out = tmp_path / "dem"
    index = vd.dem_tiles(client, files, 1.0, 10, str(out), origin=origin)
    assert sorted(tuple(t["tile"]) for t in index["tiles"]) == [(0, 0), (1, 0), (1, 1), (2, 1)]
    assert all(t["files_read"] == 1 for t in index["tiles"])
    ref = reference(files, origin, 1.0)
    assert sum(t["cells"] for t in index["tiles"]) == len(ref)
    layers = ref.layers()
    mosaic, _ = vd.mosaic(index, str(out))
    assert np.array_equal(mosaic, np.where(layers["count"] > 0, layers["elevation"], -9999.0).astype(np.float32))


def test_stale_temporaries_of_killed_writes_are_removed(inputs, client, tmp_path):
    # A worker killed mid-write (the nanny's memory limit, a lost node) leaves its temporary; the retry writes
    # under another name. Once every task has finished, the run removes its own kind of temporaries only.
    stale = ["dem_0_0.tif.tmp-4242-139912.tif", "dem_-1_3.vdb.tmp-17-5.vdb", "index.json.tmp-9-9.json",
             "tsdf_0_-3_1.vdb.tmp-1-2.vdb"]
    kept = ["mine.tif.tmp-1-2.tif", "dem_0_0.tif.bak"]
    for name in stale + kept:
        (tmp_path / name).write_bytes(b"partial")
    index = vd.dem_tiles(client, inputs, CELL, TILE, str(tmp_path))
    left = sorted(p.name for p in tmp_path.iterdir() if ".tmp-" in p.name or p.name.endswith(".bak"))
    assert left == sorted(kept)
    t = index["tiles"][0]
    assert voxfuse.ElevationMap.load(str(tmp_path / t["vdb"])).cells()["count"].sum() > 0


def test_errors(tmp_path, client):
    with pytest.raises(ValueError, match="no input"):
        vd.dem_tiles(client, [], CELL, TILE, str(tmp_path))
    bad = tmp_path / "bad.las"
    bad.write_bytes(b"x" * 300)
    with pytest.raises(voxfuse.Error, match="bad.las"):
        vd.dem_tiles(client, [str(bad)], CELL, TILE, str(tmp_path))


VOXEL, TRUNC, LEAVES = 0.25, 0.75, 8  # 16 m tiles over the ~100 m lidar pair


@pytest.fixture(scope="module")
def lidar_log():
    d = data_path("lidar_pair_fast_gicp")
    paths = [str(d / "251370668.pcd"), str(d / "251371071.pcd")]
    poses = np.stack([np.eye(4), voxfuse.read_pose_matrix(str(d / "relative.txt"))])
    single = voxfuse.Volume(VOXEL, TRUNC)
    for path, T in zip(paths, poses):
        voxfuse.integrate_scan(single, voxfuse.read_point_cloud(path).points, T, min_range=1.5)
    return paths, poses, single


def test_tiled_tsdf_equals_single_volume(lidar_log, client, tmp_path):
    paths, poses, single = lidar_log
    index = vd.tsdf_tiles(client, paths, poses, VOXEL, TRUNC, LEAVES, str(tmp_path), min_range=1.5)
    assert len(index["tiles"]) >= 8
    ijk, sdf, weight = single.voxels()
    key = {tuple(v): q for q, v in enumerate(ijk.tolist())}
    total = 0
    for t in index["tiles"]:
        tile = voxfuse.load(str(tmp_path / t["vdb"]))
        tijk, tsdf, tweight = tile.voxels()
        lo, hi = np.array(t["core_index_min"]), np.array(t["core_index_max"])
        core = np.all((tijk >= lo) & (tijk <= hi), axis=1)
        total += core.sum()
        rows = np.array([key[tuple(v)] for v in tijk[core].tolist()], dtype=np.int64)
        # Every core voxel of a tile is the single volume's voxel, bit for bit.
        assert np.array_equal(tsdf[core], sdf[rows]) and np.array_equal(tweight[core], weight[rows])
    assert total == len(sdf)  # and the cores together hold every voxel once

    # The tiles' meshes are the single volume's mesh cut along the core boxes: same triangles, no seam.
    v, t = voxfuse.extract_mesh(single)
    def rows_sorted(a):
        return a[np.lexsort(a.T[::-1])]

    expect = rows_sorted(v[t].reshape(-1, 9))
    parts = []
    for tile in index["tiles"]:
        tv, tt = voxfuse.read_mesh(str(tmp_path / tile["mesh"]))
        parts.append(tv[tt].reshape(-1, 9))
    got = rows_sorted(np.concatenate(parts))
    assert got.shape == expect.shape
    assert np.array_equal(got, rows_sorted(expect.astype(np.float32).astype(np.float64)))  # .ply: float32


def assert_tiles_equal_single(index, out_dir, single):
    """Every core voxel of every tile is the single volume's voxel bit for bit, the cores together hold each of
    its voxels once, and the tiles' meshes are its mesh cut along the core boxes (same triangles, no seam)."""
    ijk, sdf, weight = single.voxels()
    key = {tuple(v): q for q, v in enumerate(ijk.tolist())}
    total = 0
    for t in index["tiles"]:
        tijk, tsdf, tweight = voxfuse.load(str(out_dir / t["vdb"])).voxels()
        lo, hi = np.array(t["core_index_min"]), np.array(t["core_index_max"])
        core = np.all((tijk >= lo) & (tijk <= hi), axis=1)
        total += core.sum()
        rows = np.array([key[tuple(v)] for v in tijk[core].tolist()], dtype=np.int64)
        assert np.array_equal(tsdf[core], sdf[rows]) and np.array_equal(tweight[core], weight[rows])
    assert total == len(sdf)

    def rows_sorted(a):
        return a[np.lexsort(a.T[::-1])]

    v, t = voxfuse.extract_mesh(single)
    expect = rows_sorted(v[t].reshape(-1, 9).astype(np.float32).astype(np.float64))  # .ply: float32
    parts = []
    for tile in index["tiles"]:
        tv, tt = voxfuse.read_mesh(str(out_dir / tile["mesh"]))
        parts.append(tv[tt].reshape(-1, 9))
    got = rows_sorted(np.concatenate(parts))
    assert got.shape == expect.shape
    assert np.array_equal(got, expect)


DEPTH_VOXEL, DEPTH_TRUNC, DEPTH_LEAVES = 0.04, 0.12, 4  # 1.28 m tiles over the ~3 m 7-Scenes room
DEPTH_FRAMES = list(range(0, 150, 15))  # 10 frames spread over the log: more of the room, more seams


@pytest.fixture(scope="module")
def depth_log():
    d = data_path("sevenscenes_tsdf_fusion")
    log = voxfuse.read_depth_log(str(d))
    return d, log


# Both routings (exact by leaves, conservative by frustum) and both band shapes (carving: long frustum slabs).
@pytest.mark.parametrize("carving, routing", [(False, "leaves"), (True, "frustum")])
def test_tiled_depth_log_equals_single_volume(depth_log, client, tmp_path, carving, routing):
    d, log = depth_log
    single = voxfuse.Volume(DEPTH_VOXEL, DEPTH_TRUNC)
    for f in DEPTH_FRAMES:
        voxfuse.integrate_depth(single, log.load_depth(f), log.camera.K, log.frames[f].T_world_camera,
                                space_carving=carving)
    index = vd.depth_tiles(client, str(d), DEPTH_VOXEL, DEPTH_TRUNC, DEPTH_LEAVES, str(tmp_path),
                           frames=DEPTH_FRAMES, space_carving=carving, routing=routing)
    assert len(index["tiles"]) >= 8
    assert json.loads((tmp_path / "index.json").read_text())["tiles"] == index["tiles"]
    # Frames are routed: no tile needs every frame (the camera moves through the room).
    assert min(t["frames_fused"] for t in index["tiles"]) < len(DEPTH_FRAMES)
    assert_tiles_equal_single(index, tmp_path, single)
    assert not list(tmp_path.glob("*.tmp-*"))


def test_depth_box_errors(depth_log, client, tmp_path):
    _, log = depth_log
    vol = voxfuse.Volume(DEPTH_VOXEL, DEPTH_TRUNC)
    depth, K, T = log.load_depth(0), log.camera.K, log.frames[0].T_world_camera
    with pytest.raises(voxfuse.Error, match=r"box_min_m <= box_max_m .* on y"):
        voxfuse.integrate_depth(vol, depth, K, T, box=[[0.0, 1.0, 0.0], [1.0, 0.5, 1.0]])
    with pytest.raises(ValueError, match=r"shape \(2, 3\)"):
        voxfuse.integrate_depth(vol, depth, K, T, box=[0.0, 0.0, 0.0, 1.0, 1.0, 1.0])
    assert vol.active_voxel_count == 0  # nothing written by a refused call
    # An open side (inf) is allowed; a box no leaf meets gives an empty volume.
    voxfuse.integrate_depth(vol, depth, K, T, box=[[-np.inf, -np.inf, 50.0], [np.inf, np.inf, np.inf]])
    assert vol.active_voxel_count == 0
    with pytest.raises(ValueError, match="tile_leaves"):
        vd.depth_tiles(client, str(depth_log[0]), DEPTH_VOXEL, DEPTH_TRUNC, 0, str(tmp_path))
    with pytest.raises(ValueError, match="frame 150 is not in"):
        vd.depth_tiles(client, str(depth_log[0]), DEPTH_VOXEL, DEPTH_TRUNC, 4, str(tmp_path), frames=[3, 150])


def test_example_script(inputs, tmp_path):
    import os
    import sys

    examples = os.environ.get("VOXFUSE_EXAMPLES_DIR", os.path.join(os.path.dirname(__file__), "../../examples/python"))
    command = [sys.executable, os.path.join(examples, "dem_tiles_dask.py"), *inputs, "--cell", CELL, "--tile-cells",
               TILE, "--out", tmp_path, "--workers", 2, "--threads"]
    done = subprocess.run(list(map(str, command)), capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    index = json.loads((tmp_path / "index.json").read_text())
    assert len(index["tiles"]) >= 12 and (tmp_path / "dem.vrt").exists()
