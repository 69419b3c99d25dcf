"""Shared fixtures of the Python package's tests.

ctest runs them with PYTHONPATH=build/python and ORIENTRACK_BIN_DIR, ORIENTRACK_SOURCE_DIR,
ORIENTRACK_SHARED_DATA_DIR set; by hand, from the checkout:
    PYTHONPATH=build/python /usr/bin/python3 -m pytest -q python/tests
"""

import os
import pathlib
import subprocess

import numpy as np
import pytest

import orientrack

SOURCE_DIR = pathlib.Path(os.environ.get("ORIENTRACK_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BIN_DIR = pathlib.Path(os.environ.get("ORIENTRACK_BIN_DIR", SOURCE_DIR / "build" / "bin"))
SHARED_DATA_DIR = pathlib.Path(os.environ.get("ORIENTRACK_SHARED_DATA_DIR", SOURCE_DIR.parent / "shared" / "data"))


def course_file(name):
    """A course recording: ../shared/data/ece276a/NAME, or the copy in data/ (recording 1)."""
    shared = SHARED_DATA_DIR / "ece276a" / name
    if shared.is_file():
        return shared
    embedded = SOURCE_DIR / "data" / name
    if embedded.is_file():
        return embedded
    pytest.skip(f"{name}: not in {SHARED_DATA_DIR / 'ece276a'} nor {SOURCE_DIR / 'data'}")


def run_tool(name, *args):
    """Runs build/bin/NAME with --flags; returns its stdout. Fails the test on a non-zero exit."""
    tool = BIN_DIR / name
    if not tool.is_file():
        pytest.fail(f"{tool}: missing (build the tools first)")
    done = subprocess.run([str(tool), *args], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"{name} {' '.join(args)}: exit {done.returncode}: {done.stderr}"
    return done.stdout


def angle_between_rad(q1_wxyz, q2_wxyz):
    """Per-row rotation angle between two (N, 4) quaternion arrays (sign-independent, accurate near 0)."""
    w1, v1 = q1_wxyz[:, :1], q1_wxyz[:, 1:]
    w2, v2 = q2_wxyz[:, :1], q2_wxyz[:, 1:]
    # q1^-1 * q2 = (w1 w2 + v1.v2, w1 v2 - w2 v1 - v1 x v2)
    w = w1[:, 0] * w2[:, 0] + np.sum(v1 * v2, axis=1)
    v = w1 * v2 - w2 * v1 - np.cross(v1, v2)
    return 2.0 * np.arctan2(np.linalg.norm(v, axis=1), np.abs(w))


@pytest.fixture(scope="session")
def imu1_path():
    return course_file("imuRaw1.p")


@pytest.fixture(scope="session")
def vicon1_path():
    return course_file("viconRot1.p")


@pytest.fixture(scope="session")
def recording1(imu1_path):
    return orientrack.load_imu(imu1_path)


@pytest.fixture(scope="session")
def world_path():
    return SOURCE_DIR / "data" / "indoor_kiara_2k.jpg"


@pytest.fixture(scope="session")
def yaw_sweep():
    """A trajectory turning 0.95 turns about z over 4 s: (t (401,), q_wxyz (401, 4))."""
    t = np.linspace(0.0, 4.0, 401)
    yaw = 0.95 * 2.0 * np.pi * t / 4.0
    q = np.stack([np.cos(yaw / 2), np.zeros_like(yaw), np.zeros_like(yaw), np.sin(yaw / 2)], axis=1)
    return t, q


@pytest.fixture(scope="session")
def bad_inputs_dir(tmp_path_factory):
    """The bad-input corpus: tests/bad_inputs/ (committed) and what tests/make_bad_inputs.sh makes."""
    generated = tmp_path_factory.mktemp("bad_inputs") / "generated"
    args = ["bash", str(SOURCE_DIR / "tests" / "make_bad_inputs.sh"), str(generated), str(SOURCE_DIR)]
    if SHARED_DATA_DIR.is_dir():
        args.append(str(SHARED_DATA_DIR))
    subprocess.run(args, check=True, capture_output=True, timeout=60)
    return {"bad_inputs": SOURCE_DIR / "tests" / "bad_inputs", "generated": generated}
