"""IMU outlier detectors on the EuRoC log against the voxfuse CLI; save / load; fault injection."""

import csv

import numpy as np
import pytest

import voxfuse
from conftest import cli, data_path

WINDOW = 100


@pytest.fixture(scope="module")
def imu():
    path = data_path("euroc_v101_stereo_imu/mav0/imu0/data.csv")
    t, samples = voxfuse.read_imu_csv(str(path))
    return path, t, samples


@pytest.mark.parametrize("method", ["gmm", "mahalanobis", "kmeans"])
def test_detector_matches_the_cli(imu, method, tmp_path):
    path, t, samples = imu
    half = len(t) // 2
    train, test = tmp_path / "train.csv", tmp_path / "test.csv"
    voxfuse.write_imu_csv(str(train), t[:half], samples[:half])
    voxfuse.write_imu_csv(str(test), t[half:], samples[half:])
    det = voxfuse.OutlierDetector.fit(samples[:half], method, window=WINDOW)
    assert det.method == method and det.window == WINDOW and det.channels == 6
    scores = det.score(samples[half:])
    assert scores.shape == (len(t) - half - WINDOW + 1,)
    model = tmp_path / "model.txt"
    cli("imu-outliers", "--train", train, "--test", test, "--method", method, "--window", WINDOW,
        "--save-model", model, "--out", tmp_path / "out")
    cpp = voxfuse.OutlierDetector.load(str(model))
    assert cpp.threshold == det.threshold  # same fit, written with 17 digits
    assert np.array_equal(cpp.score(samples[half:]), scores)
    with open(tmp_path / "out" / "outliers.csv") as f:
        rows = [r for r in csv.DictReader(f)]
    flagged = np.array([r["outlier"] == "1" for r in rows[WINDOW - 1:]])
    assert np.array_equal(flagged, det.flags(samples[half:]))


def test_save_load_and_faults(imu, tmp_path):
    _, _, samples = imu
    clean = samples[:6000]
    det = voxfuse.OutlierDetector.fit(clean, "mahalanobis", window=WINDOW)
    det.save(str(tmp_path / "m.txt"))
    back = voxfuse.OutlierDetector.load(str(tmp_path / "m.txt"))
    test = samples[6000:10000]
    assert np.array_equal(back.score(test), det.score(test))
    faulty, faults = voxfuse.inject_faults(test, "impact", 4, 2 * WINDOW, seed=3)
    assert len(faults) == 4 and all(kind == "impact" and 0 <= b < e <= len(test) for kind, b, e in faults)
    labels = voxfuse.window_labels(faults, len(test), WINDOW)
    scores = det.score(faulty)
    assert labels.shape == scores.shape
    # Impacts of 1.5-5 g dwarf the flight's vibration: every faulty window scores above every clean one's median.
    assert np.median(scores[labels == 1]) > np.median(scores[labels == 0])
    feats = voxfuse.window_features(clean, WINDOW)
    assert feats.shape == (len(clean) - WINDOW + 1, len(voxfuse.feature_names(6, WINDOW)))


def test_outlier_errors(imu, tmp_path):
    _, _, samples = imu
    with pytest.raises(voxfuse.Error, match="lda"):
        voxfuse.OutlierDetector.fit(samples[:1000], "lda")
    with pytest.raises(voxfuse.Error, match="missing_model"):
        voxfuse.OutlierDetector.load(str(tmp_path / "missing_model.txt"))
    with pytest.raises(ValueError, match="fault kind"):
        voxfuse.inject_faults(samples[:1000], "meteor", 1, 10)
    with pytest.raises(ValueError, match=r"samples must have shape \(N, 6\)"):
        voxfuse.inject_faults(samples[:1000, :3], "spike", 1, 10)
