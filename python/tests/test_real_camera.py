"""Real cameras in the ASL dataset layout (../shared/data/euroc_micro): the same solve as
solve_trajectory's, calibration found beside the frames or given, bad files named."""

import json

import pytest

import orientrack
from conftest import SHARED_DATA_DIR, run_tool

MAV0 = SHARED_DATA_DIR / "euroc_micro" / "mav0"


@pytest.fixture(scope="module")
def euroc():
    if not (MAV0 / "cam0" / "data.csv").is_file():
        pytest.skip(f"{MAV0}: not found")
    return orientrack.load_imu(MAV0 / "imu0" / "data.csv"), orientrack.load_camera(MAV0 / "cam0")


def test_euroc_frames_as_recorded_match_the_tool(euroc, tmp_path):
    recording, camera = euroc
    assert camera.frames.shape == (95, 480, 752, 3)
    solution = orientrack.solve(recording, camera=camera)
    summary = solution.summary
    assert summary["camera_calibration"].endswith("cam0/sensor.yaml")
    assert summary["vision_used"], summary["vision_skipped_reason"]
    assert summary["frames_used"] >= 90
    assert summary["reprojection_rms_px"] < 1.0
    # solve_trajectory on the same files: the same rig and frames (the vision solve is threaded,
    # so the figures agree to a tolerance, not bit for bit).
    out = tmp_path / "summary.json"
    run_tool("solve_trajectory", f"--imu={MAV0 / 'imu0' / 'data.csv'}", f"--cam={MAV0 / 'cam0'}",
             f"--out={tmp_path / 'traj.csv'}", f"--summary={out}", "--quiet")
    tool = json.loads(out.read_text())
    assert tool["camera_calibration"] == summary["camera_calibration"]
    assert tool["frames_used"] == summary["frames_used"]
    for a, b in zip(tool["camera_body_rotation_deg"], summary["camera_body_rotation_deg"]):
        assert a == pytest.approx(b, abs=0.05)
    assert tool["camera_time_offset_s"] == pytest.approx(summary["camera_time_offset_s"], abs=5e-4)
    # The stitcher takes the same lens (found beside the frames) and the solved camera trajectory.
    panorama, report = orientrack.stitch(camera, solution.camera_trajectory, width_px=1024,
                                         return_report=True)
    assert report["frames_used"] == summary["frames_used"]
    assert 0.05 < (panorama[..., 3] == 255).mean() < 0.2  # 80 x 55 deg of the sphere


def test_calibration_keyword_none_and_bad_files(euroc, tmp_path):
    recording, camera = euroc
    # Without the file the camera is the equiangular default at the frames' size, far from the
    # lens: vision still runs (or says why not), never crashes.
    solution = orientrack.solve(recording, camera=camera, camera_calibration="none")
    assert solution.summary["camera_calibration"] == ""
    bad = tmp_path / "sensor.yaml"
    bad.write_text((MAV0 / "cam0" / "sensor.yaml").read_text().replace("intrinsics", "intrinsic"))
    with pytest.raises(ValueError, match=r"sensor\.yaml: key 'intrinsics': missing"):
        orientrack.solve(recording, camera=camera, camera_calibration=bad)
    small = tmp_path / "small.yaml"
    small.write_text((MAV0 / "cam0" / "sensor.yaml").read_text().replace("[752, 480]", "[800, 600]"))
    with pytest.raises(ValueError, match=r"frames are 480 x 752 \(rows x cols\) but .*small\.yaml's resolution is 600 x 800"):
        orientrack.solve(recording, camera=camera, camera_calibration=small)
