"""Shared fixtures of the voxfuse pytest suite.

Data: $VOXFUSE_DATA_DIR, else the configured default CMake passes as $VOXFUSE_DEFAULT_DATA_DIR (the C++ tests'
rule, test/support/test_data.hpp). Tests needing a missing dataset are skipped, naming it. The C++ reference
results come from the voxfuse CLI of the same build ($VOXFUSE_CLI), run on the same files.
"""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest


def data_dir():
    env = os.environ.get("VOXFUSE_DATA_DIR")
    if env:
        return pathlib.Path(env)
    return pathlib.Path(os.environ.get("VOXFUSE_DEFAULT_DATA_DIR", pathlib.Path(__file__).parents[3] / "shared/data"))


def data_path(relative):
    path = data_dir() / relative
    if not path.exists():
        pytest.skip(f"dataset missing: {path} (set VOXFUSE_DATA_DIR to the folder holding ../shared/data)")
    return path


def cli(*args):
    """Runs the voxfuse CLI with --json; returns the parsed JSON (skips when the CLI was not built)."""
    exe = os.environ.get("VOXFUSE_CLI")
    if not exe or not pathlib.Path(exe).exists():
        pytest.skip("the voxfuse CLI is not built (VOXFUSE_CLI unset)")
    done = subprocess.run([exe, *map(str, args), "--json"], capture_output=True, text=True, check=False)
    assert done.returncode == 0, f"voxfuse {' '.join(map(str, args))} failed:\n{done.stderr}"
    return json.loads(done.stdout)


def rotation_deg(a, b):
    """Angle of the rotation a^-1 b [deg]."""
    r = a[:3, :3].T @ b[:3, :3]
    return np.degrees(np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)))


@pytest.fixture(scope="session")
def sevenscenes():
    return data_path("sevenscenes_tsdf_fusion")
