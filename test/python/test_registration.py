"""Registration of the real lidar pair against relative.txt and against the voxfuse CLI; argument errors."""

import numpy as np
import pytest

import voxfuse
from conftest import cli, data_path, rotation_deg

# `voxfuse register --lidar`: both clouds at 0.1 m, ego returns within 1.5 m dropped, 1 m -> 0.1 m, 1e-3 steps.
LIDAR = dict(max_correspondence_distance=1.0, final_correspondence_distance=0.1, source_voxel=0.1, min_range=1.5,
             translation_eps=1e-3, rotation_eps=1e-3)


@pytest.fixture(scope="module")
def pair():
    d = data_path("lidar_pair_fast_gicp")
    return (d, voxfuse.read_point_cloud(str(d / "251371071.pcd")), voxfuse.read_point_cloud(str(d / "251370668.pcd")),
            voxfuse.read_pose_matrix(str(d / "relative.txt")))


@pytest.fixture(scope="module")
def lidar_result(pair):
    _, source, target, _ = pair
    return voxfuse.register(source, target, "plane", **LIDAR)


def test_lidar_pair_matches_reference(pair, lidar_result):
    _, _, _, T_ref = pair
    T, info = lidar_result
    assert T.shape == (4, 4) and info.converged and info.points_used > 1000
    assert np.array_equal(info.T, T)
    # The C++ test's bar against the (GICP-derived) reference: 2 cm and 0.2 degree.
    assert np.linalg.norm(T[:3, 3] - T_ref[:3, 3]) < 0.02
    assert rotation_deg(T, T_ref) < 0.2
    assert set(info.seconds_by_stage) >= {"downsample", "kdtree", "solve"}  # the crop runs inside the downsample
    assert info.hessian.shape == (6, 6) and np.allclose(info.hessian, info.hessian.T)


def test_lidar_pair_matches_the_cli(pair, lidar_result):
    d, _, _, _ = pair
    report = cli("register", "--source", d / "251371071.pcd", "--target", d / "251370668.pcd", "--lidar")
    T, info = lidar_result
    # Same code, same inputs, deterministic for any thread count: equal to the JSON's 10 significant digits.
    assert np.allclose(np.array(report["T_target_source"]).reshape(4, 4), T, rtol=0, atol=1e-9)
    assert report["iterations"] == info.iterations and report["points_used"] == info.points_used


def test_arrays_and_clouds_give_the_same_pose(pair, lidar_result):
    _, source, target, _ = pair
    T_arrays, _ = voxfuse.register(source.points, np.array(target.points), "plane", **LIDAR)
    assert np.array_equal(T_arrays, lidar_result[0])


def test_point_to_sdf_matches_the_cli(pair):
    d, source, target, _ = pair
    # `voxfuse register --method sdf` with a cloud target fuses it as one scan from its viewpoint.
    vol = voxfuse.Volume(0.1, 0.4)
    T_sensor = target.T_cloud_sensor if target.T_cloud_sensor is not None else np.eye(4)
    voxfuse.integrate_scan(vol, target.transformed(np.linalg.inv(T_sensor)), T_sensor, min_range=0.0, max_range=1e6)
    T, info = voxfuse.register(source, vol, "sdf", max_iterations=50)
    report = cli("register", "--source", d / "251371071.pcd", "--target", d / "251370668.pcd", "--method", "sdf",
                 "--voxel", 0.1, "--trunc", 0.4)
    assert np.allclose(np.array(report["T_target_source"]).reshape(4, 4), T, rtol=0, atol=1e-9)
    assert info.points_used == report["points_used"] > 0
    T2, info2 = voxfuse.register_to_sdf(vol, source, kernel_scale=0.05, max_iterations=50)
    assert np.array_equal(T2, T) and info2.iterations == info.iterations


def test_downsample_and_normals(pair):
    _, source, _, _ = pair
    down = voxfuse.voxel_downsample(source, 0.5)
    assert 0 < len(down) < len(source)
    keys = np.floor(down.points / 0.5)
    assert len(np.unique(keys, axis=0)) == len(down)  # one centroid per voxel
    cropped = voxfuse.crop_near_sensor(source, 1.5)
    assert np.all(np.linalg.norm(cropped.points, axis=1) >= 1.5)
    curvature = voxfuse.estimate_normals(down, 1.5)
    assert down.normals.shape == down.points.shape and curvature.shape == (len(down),)
    ok = np.isfinite(curvature)
    assert np.allclose(np.linalg.norm(down.normals[ok], axis=1), 1.0)


def test_registration_errors(pair):
    _, source, target, _ = pair
    with pytest.raises(ValueError, match="method"):
        voxfuse.register(source, target, "gicp")
    with pytest.raises(TypeError, match="Volume"):
        voxfuse.register(source, target, "sdf")
    with pytest.raises(ValueError, match=r"source must have shape \(N, 3\)"):
        voxfuse.register(np.zeros((10, 2)), target)
    with pytest.raises(TypeError, match="target must be a voxfuse.PointCloud"):
        voxfuse.register(source, "cloud.pcd")
    with pytest.raises(voxfuse.Error):  # C++ config check: final distance above the first
        voxfuse.register(source, target, max_correspondence_distance=0.1, final_correspondence_distance=1.0)
