"""Depth and scan integration through NumPy against the C++ reader path and the voxfuse CLI on 7-Scenes frames."""

import threading

import numpy as np
import pytest

import voxfuse
from conftest import cli

FRAMES = 8


def fuse_python(log, frames, as_uint16):
    vol = voxfuse.Volume(0.02)  # the CLI's defaults: 2 cm voxels, 3-voxel truncation, depth 0.1-5 m
    for i in range(frames):
        depth = log.load_depth(i)
        if as_uint16:
            # Back to the PNG's millimetres (exact: mm / 1000 in float32 rounds back to the same integer).
            depth = np.round(depth * log.depth_scale).astype(np.uint16)
        voxfuse.integrate_depth(vol, depth, log.camera.K, log.frames[i].T_world_camera,
                                depth_scale=log.depth_scale, max_depth=5.0)
    return vol


@pytest.fixture(scope="module")
def log(sevenscenes):
    return voxfuse.read_depth_log(str(sevenscenes))


@pytest.fixture(scope="module")
def fused(log):
    return fuse_python(log, FRAMES, as_uint16=True)


def test_depth_log_reader(log):
    assert log.layout == "7scenes" and len(log) == 150 and log.depth_scale == 1000.0
    cam = log.camera
    assert (cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy) == (640, 480, 585, 585, 320, 240)
    depth = log.load_depth(0)
    assert depth.shape == (480, 640) and depth.dtype == np.float32
    # SOURCE.md: frame 0 valid range 801-3493 mm.
    assert depth[depth > 0].min() == pytest.approx(0.801) and depth.max() == pytest.approx(3.493)
    T = log.frames[0].T_world_camera
    assert T.shape == (4, 4) and np.allclose(T[3], [0, 0, 0, 1])


def test_uint16_and_float_paths_agree(log, fused):
    # uint16 + depth_scale is converted exactly as the C++ PNG reader converts, so the volumes are identical.
    from_float = fuse_python(log, FRAMES, as_uint16=False)
    for a, b in zip(fused.voxels(), from_float.voxels()):
        assert np.array_equal(a, b)


def test_matches_the_cli(log, fused, sevenscenes, tmp_path):
    out = tmp_path / "fuse"
    report = cli("fuse", "--depth-log", sevenscenes, "--max-frames", FRAMES, "--out", out)
    cpp = voxfuse.load(str(out / "map.vdb"))
    assert cpp.active_voxel_count == fused.active_voxel_count
    for a, b in zip(fused.voxels(), cpp.voxels()):
        assert np.array_equal(a, b)
    vertices, triangles = voxfuse.extract_mesh(fused)
    v_cpp, t_cpp = voxfuse.read_mesh(str(out / "mesh.ply"))
    assert np.array_equal(triangles, t_cpp)
    # mesh.ply stores float32 coordinates.
    assert np.array_equal(vertices.astype(np.float32), v_cpp.astype(np.float32))
    assert report is not None


def test_non_contiguous_and_camera_object(log):
    depth = np.round(log.load_depth(0) * 1000).astype(np.uint16)
    padded = np.zeros((480, 1280), np.uint16)
    padded[:, ::2] = depth
    view = padded[:, ::2]  # strided: every other column
    assert not view.flags.c_contiguous
    a, b = voxfuse.Volume(0.04), voxfuse.Volume(0.04)
    T = log.frames[0].T_world_camera
    sa = voxfuse.integrate_depth(a, depth, log.camera, T)
    sb = voxfuse.integrate_depth(b, view, log.camera.K, T)
    assert sa.points == sb.points > 0 and sa.voxel_updates == sb.voxel_updates
    for x, y in zip(a.voxels(), b.voxels()):
        assert np.array_equal(x, y)


def test_depth_errors(log):
    vol = voxfuse.Volume(0.04)
    T = log.frames[0].T_world_camera
    depth = log.load_depth(0)
    with pytest.raises(TypeError, match="uint16 .* or float32"):
        voxfuse.integrate_depth(vol, depth.astype(np.float64), log.camera.K, T)
    with pytest.raises(ValueError, match=r"depth must have shape \(H, W\)"):
        voxfuse.integrate_depth(vol, depth[None], log.camera.K, T)
    with pytest.raises(ValueError, match="4x4"):
        voxfuse.integrate_depth(vol, depth, log.camera.K, T[:3])
    with pytest.raises(ValueError, match="weighting"):
        voxfuse.integrate_depth(vol, depth, log.camera.K, T, weighting="gaussian")
    with pytest.raises(voxfuse.Error, match="depth"):  # the C++ check: min_depth above max_depth
        voxfuse.integrate_depth(vol, depth, log.camera.K, T, min_depth=3.0, max_depth=2.0)
    assert vol.active_voxel_count == 0  # nothing was written


def test_gil_is_released_while_fusing(log):
    depth = log.load_depth(0)
    T = log.frames[0].T_world_camera
    count = [0]
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            count[0] += 1

    thread = threading.Thread(target=spin)
    thread.start()
    try:
        vol = voxfuse.Volume(0.01)
        before = count[0]
        voxfuse.integrate_depth(vol, depth, log.camera.K, T, max_depth=5.0)
        during = count[0] - before
    finally:
        stop.set()
        thread.join()
    # With the GIL held the spinning thread could not run during the C++ call at all.
    assert during > 1000


def test_scan_integration_of_a_plane():
    # A lidar at 1 m above the plane z = 0 sees a grid of returns on it.
    xs, ys = np.meshgrid(np.linspace(-2, 2, 81), np.linspace(-2, 2, 81))
    points_sensor = np.stack([xs.ravel(), ys.ravel(), -np.ones(xs.size)], 1)
    T = np.eye(4)
    T[2, 3] = 1.0
    a, b, c = voxfuse.Volume(0.05), voxfuse.Volume(0.05), voxfuse.Volume(0.05)
    stats = voxfuse.integrate_scan(a, points_sensor, T, min_range=0.1)
    voxfuse.integrate_scan(b, voxfuse.PointCloud(points_sensor), T, min_range=0.1)
    voxfuse.integrate_scan(c, points_sensor.astype(np.float32), T, min_range=0.1)
    assert stats.points == len(points_sensor)
    for x, y in zip(a.voxels(), b.voxels()):
        assert np.array_equal(x, y)
    # float32 input is converted to float64 first: the float32-rounded points give the same volume.
    d = voxfuse.Volume(0.05)
    voxfuse.integrate_scan(d, points_sensor.astype(np.float32).astype(np.float64), T, min_range=0.1)
    for x, y in zip(c.voxels(), d.voxels()):
        assert np.array_equal(x, y)
    vertices, _ = voxfuse.extract_mesh(a)
    inner = np.all(np.abs(vertices[:, :2]) < 1.5, axis=1)
    # Every voxel centre gets the sign of its side of the plane, so a crossing lies on an edge between voxels on
    # either side: within one voxel of z = 0; most within a few millimetres.
    assert np.abs(vertices[inner, 2]).max() < 0.05
    assert np.median(np.abs(vertices[inner, 2])) < 0.005
    with pytest.raises(ValueError, match="colors must have one row per point"):
        voxfuse.integrate_scan(a, points_sensor, T, colors=np.zeros((3, 3)))
