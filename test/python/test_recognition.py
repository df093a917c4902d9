"""Part detection on PCL's tutorial scene against `voxfuse detect` on the same files."""

import numpy as np
import pytest

import voxfuse
from conftest import cli, data_path


@pytest.fixture(scope="module")
def files():
    d = data_path("pcl_object_recognition")
    return d / "milk_cartoon_all_small_clorox.pcd", d / "milk.pcd"


def test_detect_matches_the_cli(files):
    scene_file, model_file = files
    scene = voxfuse.read_point_cloud(str(scene_file))
    model = voxfuse.read_point_cloud(str(model_file))
    instances = voxfuse.detect_part(scene, model)
    report = cli("detect", "--scene", scene_file, "--model", model_file, "--max-instances", 1000)
    assert len(instances) == len(report["instances"])
    for ours, theirs in zip(instances, report["instances"]):
        assert ours.verified == theirs["verified"] and ours.inliers == theirs["inliers"]
        T_cli = np.array(theirs["T_scene_model"]).reshape(4, 4)
        assert np.allclose(ours.T_scene_model, T_cli, rtol=0, atol=1e-9)
        assert ours.score == pytest.approx(theirs["score"], rel=1e-9)  # JSON: 10 significant digits


def test_detect_errors(files):
    scene_file, _ = files
    scene = voxfuse.read_point_cloud(str(scene_file))
    with pytest.raises(ValueError, match="keypoints"):
        voxfuse.detect_part(scene, scene, keypoints="orb")
    with pytest.raises(ValueError, match="roi"):
        voxfuse.detect_part(scene, scene, roi=(0, 0, 0))
    with pytest.raises(voxfuse.Error):
        voxfuse.detect_part(scene, np.zeros((0, 3)))  # an empty model
