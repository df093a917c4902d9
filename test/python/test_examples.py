"""Each examples/python script run end to end on real data into tmp_path, with a small workload."""

import os
import pathlib
import subprocess
import sys

import numpy as np

import voxfuse
from conftest import data_path

EXAMPLES = pathlib.Path(os.environ.get("VOXFUSE_EXAMPLES_DIR", pathlib.Path(__file__).parents[2] / "examples/python"))


def run(script, *args):
    done = subprocess.run([sys.executable, str(EXAMPLES / script), *map(str, args)], capture_output=True, text=True,
                          check=False)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_fuse_depth_log(tmp_path):
    out = run("fuse_depth_log.py", data_path("sevenscenes_tsdf_fusion"), tmp_path, "--max-frames", 3, "--voxel",
              0.04)
    assert "3 frames" in out
    vertices, triangles = voxfuse.read_mesh(str(tmp_path / "mesh.ply"))
    assert len(triangles) > 1000
    assert voxfuse.load(str(tmp_path / "map.vdb")).voxel_size == 0.04
    preview = voxfuse.read_rgb(str(tmp_path / "preview.png"))
    assert preview.shape == (480, 640, 3) and (preview.sum(axis=2) > 0).mean() > 0.5  # most pixels hit the map


def test_dem_from_las(tmp_path):
    las = data_path("aerial_lidar_las/file_with_both_wkt_and_geotiff_vlrs.las")
    out = run("dem_from_las.py", las, "--cell", 1.0, "--out", tmp_path, "--class", 2)
    assert "observed" in out
    tif = voxfuse.read_geotiff(str(tmp_path / "dem.tif"))
    # SOURCE.md: a 60 m x 40 m tile, z 1352.7..1404.0; ground cells lie within that range.
    elevation = tif["bands"][0][tif["bands"][0] != tif["nodata"]]
    assert elevation.size > 1000 and elevation.min() >= 1352.0 and elevation.max() <= 1404.5
    assert voxfuse.read_rgb(str(tmp_path / "hillshade.png")).shape[:2] == tif["bands"][0].shape


def test_register_scans(tmp_path):
    d = data_path("lidar_pair_fast_gicp")
    out = run("register_scans.py", d / "251371071.pcd", d / "251370668.pcd", "--lidar", "--reference",
              d / "relative.txt", "--out", tmp_path / "T.txt")
    assert "converged" in out and "error against" in out
    T = voxfuse.read_pose_matrix(str(tmp_path / "T.txt"))
    T_ref = voxfuse.read_pose_matrix(str(d / "relative.txt"))
    assert np.linalg.norm(T[:3, 3] - T_ref[:3, 3]) < 0.02  # the C++ test's bar
