"""Readers and writers: round trips, zero-copy views, and errors naming the file."""

import numpy as np
import pytest

import voxfuse
from conftest import data_path

rng = np.random.default_rng(7)


def test_point_cloud_views_share_the_cpp_storage():
    pts = rng.normal(size=(100, 3))
    cloud = voxfuse.PointCloud(pts)
    view = cloud.points
    assert view.dtype == np.float64 and view.shape == (100, 3)
    assert not np.shares_memory(view, pts)  # copied once on construction
    assert np.shares_memory(view, cloud.points)  # then every access is the same C++ buffer
    view[0] = [1, 2, 3]
    assert np.array_equal(cloud.points[0], [1, 2, 3])
    assert cloud.normals.shape == (0, 3) and cloud.T_cloud_sensor is None
    with pytest.raises(ValueError, match="one row per point"):
        cloud.normals = np.zeros((3, 3))


def test_outputs_are_not_copied():
    vol = voxfuse.Volume(0.1)
    vol.set_voxel(0, 0, 0, 0.0, 1.0)
    ijk, _, _ = vol.voxels()
    assert ijk.flags.owndata is False and ijk.base is not None  # a view of the moved C++ vector


@pytest.mark.parametrize("ext", ["ply", "pcd"])
@pytest.mark.parametrize("float64", [False, True])
def test_cloud_round_trip(tmp_path, ext, float64):
    pts = rng.uniform(-5, 5, size=(500, 3))
    normals = rng.normal(size=(500, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    path = tmp_path / f"c.{ext}"
    voxfuse.write_point_cloud(str(path), voxfuse.PointCloud(pts, normals), float64=float64)
    back = voxfuse.read_point_cloud(str(path))
    expect = pts if float64 else pts.astype(np.float32).astype(np.float64)
    assert np.array_equal(back.points, expect)
    assert np.allclose(back.normals, normals, atol=1e-6)


def test_mesh_round_trip(tmp_path):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    t = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], np.int32)
    voxfuse.write_mesh(str(tmp_path / "m.ply"), v, t)
    v2, t2 = voxfuse.read_mesh(str(tmp_path / "m.ply"))
    assert np.array_equal(v2, v) and np.array_equal(t2, t)
    model = voxfuse.sample_mesh_surface(v, t, spacing=0.05)
    assert len(model) > 100 and model.normals.shape == model.points.shape


def test_trajectories_and_poses(tmp_path):
    poses = np.stack([voxfuse.look_at(rng.normal(size=3), [0, 0, 0]) for _ in range(5)])
    voxfuse.write_kitti_trajectory(str(tmp_path / "k.txt"), poses)
    _, back = voxfuse.read_kitti_trajectory(str(tmp_path / "k.txt"))
    assert np.allclose(back, poses, atol=1e-12)
    stamps = np.arange(5) * 0.1
    voxfuse.write_tum_trajectory(str(tmp_path / "t.txt"), stamps, poses)
    t2, back2 = voxfuse.read_tum_trajectory(str(tmp_path / "t.txt"))
    assert np.array_equal(t2, stamps) and np.allclose(back2, poses, atol=1e-9)
    voxfuse.write_pose_matrix(str(tmp_path / "p.txt"), poses[0])
    assert np.array_equal(voxfuse.read_pose_matrix(str(tmp_path / "p.txt")), poses[0])
    errors = voxfuse.evaluate_trajectory(poses, poses)
    assert errors["pairs"] == 5 and errors["ate_rmse"] < 1e-9


def test_depth_png_round_trip(tmp_path):
    depth = np.round(rng.uniform(0.5, 4.0, size=(12, 16)) * 1000).astype(np.uint16)
    voxfuse.write_depth_png(str(tmp_path / "d.png"), depth, 1000.0)
    back = voxfuse.read_depth_png(str(tmp_path / "d.png"), 1000.0)
    assert back.dtype == np.float32 and np.array_equal(np.round(back * 1000).astype(np.uint16), depth)
    rgb = rng.integers(0, 255, size=(12, 16, 3), dtype=np.uint8)
    voxfuse.write_png(str(tmp_path / "c.png"), rgb)
    assert np.array_equal(voxfuse.read_rgb(str(tmp_path / "c.png")), rgb)


def test_las_round_trip(tmp_path):
    pts = rng.uniform(0, 100, size=(1000, 3)) + [500000.0, 4000000.0, 100.0]
    voxfuse.write_las(str(tmp_path / "p.las"), pts, scale=0.001)
    las = voxfuse.read_las(str(tmp_path / "p.las"))
    # Stored as int32 millimetres: each coordinate within half a millimetre, in float64 far from the origin.
    assert np.max(np.abs(las.xyz - pts)) <= 0.0005 + 1e-9


def test_imu_csv_round_trip(tmp_path):
    t, samples = voxfuse.read_imu_csv(str(data_path("euroc_v101_stereo_imu/mav0/imu0/data.csv")))
    assert t.dtype == np.int64 and samples.shape == (len(t), 6) and np.all(np.diff(t) > 0)
    voxfuse.write_imu_csv(str(tmp_path / "imu.csv"), t[:500], samples[:500])
    t2, s2 = voxfuse.read_imu_csv(str(tmp_path / "imu.csv"))
    assert np.array_equal(t2, t[:500]) and np.array_equal(s2, samples[:500])


@pytest.mark.parametrize("reader", [voxfuse.read_point_cloud, voxfuse.read_mesh, voxfuse.read_pose_matrix,
                                    voxfuse.read_depth_log, voxfuse.read_imu_csv, voxfuse.read_kitti_scan,
                                    voxfuse.read_tum_trajectory, voxfuse.read_rgb])
def test_missing_files_raise_naming_them(tmp_path, reader):
    name = "does_not_exist" + {voxfuse.read_point_cloud: ".pcd", voxfuse.read_mesh: ".ply",
                               voxfuse.read_kitti_scan: ".bin", voxfuse.read_rgb: ".png"}.get(reader, ".txt")
    with pytest.raises(voxfuse.Error, match="does_not_exist"):
        reader(str(tmp_path / name))


def test_writer_errors(tmp_path):
    with pytest.raises(ValueError, match=".ply or .pcd"):
        voxfuse.write_point_cloud(str(tmp_path / "c.xyz"), np.zeros((3, 3)))
    with pytest.raises(voxfuse.Error, match="no_folder"):
        voxfuse.write_point_cloud(str(tmp_path / "no_folder" / "c.ply"), np.zeros((3, 3)))
