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


def reference(files, origin):
    dem = voxfuse.ElevationMap(CELL, origin)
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


def test_errors(tmp_path, client):
    with pytest.raises(ValueError, match="no input"):
        vd.dem_tiles(client, [], CELL, TILE, str(tmp_path))
    bad = tmp_path / "bad.las"
    bad.write_bytes(b"x" * 300)
    with pytest.raises(voxfuse.Error, match="bad.las"):
        vd.dem_tiles(client, [str(bad)], CELL, TILE, str(tmp_path))
