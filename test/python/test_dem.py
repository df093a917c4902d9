"""Elevation maps from LAS and from a volume against the voxfuse CLI's GeoTIFF; layers, round trips, errors."""

import numpy as np
import pytest

import voxfuse
from conftest import cli, data_path

CELL = 25.0  # simple.las is in US survey feet, 1065 points over ~3400 x 4600 ft


@pytest.fixture(scope="module")
def las_file():
    return data_path("aerial_lidar_las/simple.las")


@pytest.fixture(scope="module")
def dem(las_file):
    return voxfuse.elevation_map_from_las(str(las_file), CELL)


def test_las_reader(las_file):
    las = voxfuse.read_las(str(las_file))
    assert len(las) == 1065 and las.header["point_format"] == 3 and las.header["version"] == (1, 2)
    assert las.points.dtype == np.float64 and las.xyz.dtype == np.float64
    assert np.array_equal(las.xyz, las.origin + las.points)
    lo, hi = las.xyz.min(axis=0), las.xyz.max(axis=0)
    # SOURCE.md: x 635620..638983, y 848900..853535, z 406.6..586.4.
    assert lo == pytest.approx([635620, 848900, 406.6], abs=1.0) and hi == pytest.approx([638983, 853535, 586.4],
                                                                                          abs=1.0)
    assert las.colors.shape == (1065, 3) and las.gps_time.shape == (1065,)
    assert las.classification.dtype == np.uint8 and las.intensity.dtype == np.uint16
    cloud = voxfuse.read_point_cloud(str(las_file))  # world coordinates
    assert np.array_equal(cloud.points, las.xyz)


def test_laz_decodes_to_the_las_points():
    las = voxfuse.read_las(str(data_path("laz_las_pairs/simple.las")))
    laz = voxfuse.read_las(str(data_path("laz_las_pairs/simple.laz")))
    assert np.array_equal(las.xyz, laz.xyz) and np.array_equal(las.intensity, laz.intensity)


def test_dem_matches_the_cli_geotiff(dem, las_file, tmp_path):
    report = cli("dem", "--las", las_file, "--cell", CELL, "--out", tmp_path)
    tif = voxfuse.read_geotiff(str(tmp_path / "dem.tif"))
    layers = dem.layers()
    elevation = layers["elevation"]
    assert elevation.shape == tif["bands"][0].shape
    # Same georeference (exact: both are origin + index * cell in double).
    assert layers["geotransform"] == tif["geotransform"]
    observed = layers["count"] > 0
    band = tif["bands"][0]
    assert np.array_equal(band == tif["nodata"], ~observed)
    # The GeoTIFF stores float32 of the same double elevation.
    assert np.array_equal(band[observed], elevation[observed].astype(np.float32))
    assert report["cells"] == len(dem) and (report["height"], report["width"]) == elevation.shape
    raster = dem.raster()
    assert np.array_equal(raster.elevation, band)


def test_layers_and_cells_agree(dem):
    cells = dem.cells()
    layers = dem.layers()
    i_min, i_max, j_min, j_max = dem.bounds
    assert layers["mean"].shape == (j_max - j_min + 1, i_max - i_min + 1)
    assert cells["count"].sum() + cells["gated"].sum() == 1065
    rows, cols = layers["j_max"] - cells["j"], cells["i"] - layers["i_min"]
    assert np.array_equal(layers["count"][rows, cols], cells["count"])
    ok = cells["count"] > 0
    assert np.array_equal(layers["mean"][rows[ok], cols[ok]], cells["mean"][ok])
    assert np.allclose(layers["elevation"][rows[ok], cols[ok]], dem.origin[2] + cells["mean"][ok].astype(float))
    # sample() at an observed cell centre returns its elevation (bilinear needs all 4 neighbours, else the cell).
    q = int(np.flatnonzero(ok)[0])
    x = dem.origin[0] + (cells["i"][q] + 0.5) * CELL
    y = dem.origin[1] + (cells["j"][q] + 0.5) * CELL
    assert dem.sample(x, y) == pytest.approx(dem.origin[2] + cells["mean"][q], abs=1e-3)


def test_round_trip_and_outputs(dem, tmp_path):
    dem.save(str(tmp_path / "dem.vdb"))
    back = voxfuse.ElevationMap.load(str(tmp_path / "dem.vdb"))
    for name in ("mean", "variance", "count", "min", "max"):
        assert np.array_equal(back.layers()[name], dem.layers()[name], equal_nan=True)
    dem.write_hillshade(str(tmp_path / "hill.png"))
    rgb = voxfuse.read_rgb(str(tmp_path / "hill.png"))
    assert rgb.shape == dem.layers()["mean"].shape + (3,)
    dem.write_geotiff(str(tmp_path / "dem.tif"), epsg=2994)
    assert voxfuse.read_geotiff(str(tmp_path / "dem.tif"))["epsg"] == 2994


def test_dem_from_points_and_from_volume(tmp_path):
    # A flat floor at z = 0.25 fused as points and as a TSDF.
    xs, ys = np.meshgrid(np.arange(0.0, 2.0, 0.05), np.arange(0.0, 1.0, 0.05))
    points = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, 0.25)], 1)
    dem = voxfuse.elevation_map_from_points(points, 0.1, origin=[0, 0, 0])
    assert len(dem) == 200
    assert np.allclose(dem.cells()["mean"], 0.25)
    vol = voxfuse.Volume(0.05)
    T = np.eye(4)
    T[:3, 3] = [1.0, 0.5, 1.25]
    voxfuse.integrate_scan(vol, points - T[:3, 3], T, min_range=0.0)
    vdem = voxfuse.dem_from_volume(vol)
    heights = vdem.layers()["elevation"]
    # Returns 5 cm apart in 5 cm voxels: the crossings scatter by up to a voxel, but centre on the floor.
    assert np.nanmedian(np.abs(heights - 0.25)) < 0.01
    voxfuse.save(vol, str(tmp_path / "floor.vdb"))
    cli("dem", "--map", tmp_path / "floor.vdb", "--cell", 0.05, "--out", tmp_path / "out")
    tif = voxfuse.read_geotiff(str(tmp_path / "out" / "dem.tif"))
    observed = np.isfinite(heights)
    assert tif["geotransform"] == vdem.layers()["geotransform"]
    assert np.array_equal(tif["bands"][0][observed], heights[observed].astype(np.float32))
    assert np.all(tif["bands"][0][~observed] == tif["nodata"])


def test_dem_errors(tmp_path):
    with pytest.raises(voxfuse.Error, match="cell_size"):
        voxfuse.ElevationMap(0.0)
    with pytest.raises(voxfuse.Error, match="no cells"):
        voxfuse.ElevationMap(1.0).layers()
    with pytest.raises(voxfuse.Error, match="missing.las"):
        voxfuse.read_las(str(tmp_path / "missing.las"))
    with pytest.raises(voxfuse.Error, match="missing.tif"):
        voxfuse.read_geotiff(str(tmp_path / "missing.tif"))
