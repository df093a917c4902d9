"""Volume, voxel access, mesh extraction, raycasting, sampling, .vdb round trips and their errors."""

import numpy as np
import pytest

import voxfuse

VOXEL = 0.02
RADIUS = 0.3


@pytest.fixture(scope="module")
def sphere():
    """A volume holding the exact SDF of a sphere of radius 0.3 m at the origin in a band of 3 voxels."""
    vol = voxfuse.Volume(VOXEL, 3 * VOXEL)
    r = int(np.ceil((RADIUS + 3 * VOXEL) / VOXEL)) + 1
    g = np.arange(-r, r + 1)
    ijk = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    sdf = np.linalg.norm(ijk * VOXEL, axis=1) - RADIUS
    for (i, j, k), d in zip(ijk[np.abs(sdf) < 3 * VOXEL], sdf[np.abs(sdf) < 3 * VOXEL]):
        vol.set_voxel(int(i), int(j), int(k), float(d), 1.0)
    return vol


def test_construction_and_defaults():
    vol = voxfuse.Volume(0.05)
    assert vol.voxel_size == 0.05
    assert vol.truncation == pytest.approx(0.15)  # 3 voxels by default
    assert vol.empty and vol.active_voxel_count == 0
    with pytest.raises(voxfuse.Error, match="voxel"):
        voxfuse.Volume(-1.0)
    assert issubclass(voxfuse.Error, RuntimeError)


def test_voxels_match_get_voxel(sphere):
    ijk, sdf, weight = sphere.voxels()
    assert ijk.dtype == np.int32 and ijk.shape == (sphere.active_voxel_count, 3)
    assert sdf.dtype == np.float32 and np.all(weight == 1.0)
    for q in (0, len(sdf) // 2, len(sdf) - 1):
        s, w = sphere.get_voxel(*map(int, ijk[q]))
        assert s == sdf[q] and w == weight[q]
    assert sphere.get_voxel(0, 0, 0) is None  # the centre is deeper than the band: unobserved
    # Stored distances are the exact ones rounded to the codec's step truncation / 32767.
    exact = np.linalg.norm(ijk * VOXEL, axis=1) - RADIUS
    assert np.max(np.abs(sdf - exact)) <= 0.5 * sphere.truncation / 32767 + 1e-7


def test_mesh_lies_on_the_sphere(sphere):
    vertices, triangles = voxfuse.extract_mesh(sphere)
    assert vertices.dtype == np.float64 and vertices.shape[1] == 3
    assert triangles.dtype == np.int32 and triangles.max() < len(vertices)
    # Linear interpolation of the exact SDF along an edge of length v misses a sphere of radius r by at most
    # v^2 / (8 r) = 0.17 mm; the codec adds 1e-6 m.
    err = np.abs(np.linalg.norm(vertices, axis=1) - RADIUS)
    assert err.max() < VOXEL**2 / (8 * RADIUS) + 1e-5
    v2, t2, n2 = voxfuse.extract_mesh(sphere, normals=True)
    assert np.array_equal(v2, vertices) and np.array_equal(t2, triangles)
    # Normals are the normalised SDF gradient: radial on a sphere.
    radial = vertices / np.linalg.norm(vertices, axis=1, keepdims=True)
    assert np.min(np.sum(n2 * radial, axis=1)) > 0.99


def test_raycast_hits_the_sphere(sphere):
    K = np.array([[200.0, 0, 31.5], [0, 200.0, 23.5], [0, 0, 1]])
    T = voxfuse.look_at([0, 0, -1.5], [0, 0, 0], [0, -1, 0])
    depth, normals = voxfuse.raycast(sphere, K, T, width=64, height=48)
    assert depth.shape == (48, 64) and depth.dtype == np.float32 and normals.shape == (48, 64, 3)
    hit = depth > 0
    assert hit.sum() > 100
    # Every hit lies on the sphere: the camera ray at the returned z-depth ends within a few tenths of a
    # millimetre of radius 0.3 (crossing found by trilinear interpolation; we allow 1 mm).
    v, u = np.nonzero(hit)
    rays = np.stack([(u - 31.5) / 200.0, (v - 23.5) / 200.0, np.ones_like(u, float)], 1) * depth[hit][:, None]
    world = rays @ T[:3, :3].T + T[:3, 3]
    assert np.max(np.abs(np.linalg.norm(world, axis=1) - RADIUS)) < 1e-3
    rgb = voxfuse.shade_normals(depth, normals)
    assert rgb.shape == (48, 64, 3) and rgb.dtype == np.uint8
    assert np.all(rgb[~hit] == 0) and np.all(rgb[hit].sum(axis=1) > 0)
    with pytest.raises(ValueError, match="width and height"):
        voxfuse.raycast(sphere, K, T)


def test_sample_sdf(sphere):
    points = np.array([[0.3, 0.0, 0.0], [0.0, 0.31, 0.0], [0.0, 0.0, 0.0]])
    sdf, grad, weight = sphere.sample(points)
    assert sdf[0] == pytest.approx(0.0, abs=1e-3) and sdf[1] == pytest.approx(0.01, abs=1e-3)
    assert np.isnan(sdf[2]) and weight[2] == 0  # out of the observed band
    assert grad[0] == pytest.approx([1, 0, 0], abs=0.05)


def test_save_load_round_trip(sphere, tmp_path):
    path = tmp_path / "sphere.vdb"
    voxfuse.save(sphere, str(path))
    loaded = voxfuse.load(str(path))
    assert loaded.voxel_size == sphere.voxel_size and loaded.truncation == sphere.truncation
    for a, b in zip(sphere.voxels(), loaded.voxels()):
        assert np.array_equal(a, b)  # bit-exact
    info = voxfuse.volume_info(str(path))
    assert info["active_voxel_count"] == sphere.active_voxel_count
    loaded2 = voxfuse.Volume.load(str(path))
    assert loaded2.active_voxel_count == sphere.active_voxel_count


def test_load_errors_name_the_file(tmp_path):
    missing = tmp_path / "nope.vdb"
    with pytest.raises(voxfuse.Error, match="nope.vdb"):
        voxfuse.load(str(missing))
    bad = tmp_path / "bad.vdb"
    bad.write_text("not a vdb")
    with pytest.raises(voxfuse.Error, match="bad.vdb"):
        voxfuse.load(str(bad))


def test_argument_errors(sphere):
    with pytest.raises(ValueError, match=r"points must have shape \(N, 3\)"):
        sphere.sample(np.zeros((4, 2)))
    with pytest.raises(TypeError, match="float64 or float32"):
        sphere.sample(np.zeros((4, 3), dtype=np.int64))
    with pytest.raises(ValueError, match="4x4"):
        voxfuse.raycast(sphere, np.eye(3), np.eye(3), width=4, height=4)
    with pytest.raises(ValueError, match="rigid"):
        voxfuse.raycast(sphere, np.eye(3), np.diag([2.0, 1, 1, 1]), width=4, height=4)
    with pytest.raises(ValueError, match="skew"):
        voxfuse.raycast(sphere, [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]], np.eye(4), width=4, height=4)
