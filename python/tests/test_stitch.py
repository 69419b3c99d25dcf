"""render_camera_frames() and stitch() give what the tools give, and a rendered-then-stitched
sequence reproduces the world photograph."""

import json

import numpy as np
import pytest

import orientrack
from conftest import run_tool

# Keys only the tools write: their files (and stitch_panorama's PSNR against --reference).
STITCH_CLI_FILE_KEYS = {"cam", "trajectory", "out", "exclude_frames_from", "read_time_s",
                        "reference", "psnr_db", "psnr_aligned_db", "alignment_rotation_deg", "psnr_covered_pixels",
                        "alignment_evaluations", "alignment_time_s"}
RENDER_CLI_FILE_KEYS = {"world", "trajectory", "out", "format"}
TIMING_KEYS = {"stitch_time_s", "megapixels_per_s", "render_time_s"}


@pytest.fixture(scope="module")
def rendered(world_path, yaw_sweep):
    camera, report = orientrack.render_camera_frames(world_path, yaw_sweep, rate_hz=5, return_report=True)
    return camera, report


def test_render_equals_the_cli(tmp_path, world_path, yaw_sweep, rendered):
    camera, report = rendered
    assert len(camera) == report["frames"] == 21  # 0, 0.2, ..., 4 s
    np.testing.assert_allclose(camera.t, np.arange(21) * 0.2, atol=1e-12)
    assert camera.frames.shape == (21, 240, 320, 3) and camera.frames.dtype == np.uint8
    trajectory_csv = tmp_path / "sweep.csv"
    orientrack.save_trajectory(trajectory_csv, yaw_sweep)
    line = run_tool("render_camera_frames", f"--world={world_path}", f"--trajectory={trajectory_csv}",
                    f"--out={tmp_path / 'cam.p'}", "--rate_hz=5")
    cli_report = json.loads(line)
    assert [key for key in cli_report if key not in RENDER_CLI_FILE_KEYS] == list(report)
    assert set(cli_report) - set(report) == RENDER_CLI_FILE_KEYS
    for key, value in report.items():
        if key not in TIMING_KEYS:
            assert value == cli_report[key], key
    cli = orientrack.load_camera(tmp_path / "cam.p")
    # The CSV rounds the trajectory to 9 decimals: frames equal but for rare 1-level differences.
    difference = np.abs(cli.frames.astype(int) - camera.frames.astype(int))
    assert difference.max() <= 1 and np.mean(difference > 0) < 1e-3
    np.testing.assert_allclose(cli.t, camera.t, atol=1e-9)
    # From the same trajectory file, the same bytes.
    same = orientrack.render_camera_frames(world_path, trajectory_csv, rate_hz=5)
    np.testing.assert_array_equal(same.frames, cli.frames)


def test_rendered_then_stitched_reproduces_the_world(world_path, yaw_sweep, rendered):
    camera, _ = rendered
    panorama, report = orientrack.stitch(camera, yaw_sweep, width_px=1024, return_report=True)
    assert panorama.shape == (512, 1024, 4) and panorama.dtype == np.uint8
    assert report["frames_used"] == len(camera) and report["frames_skipped"] == 0
    # A 60 x 45 deg camera turning 342 deg about z at the horizon covers about 45/180 of the rows.
    assert 0.2 < report["covered_fraction"] < 0.3
    alpha = panorama[:, :, 3]
    assert set(np.unique(alpha)) == {0, 255}
    assert np.all(panorama[alpha == 0][:, :3] == 0)
    assert alpha[256, :].mean() > 0.9 * 255 and alpha[0, :].max() == 0
    psnr = orientrack.covered_psnr(panorama, world_path)
    assert psnr["psnr_db"] > 35.0 and psnr["covered_pixels"] == int((alpha == 255).sum())
    # A trajectory that is wrong by 2 degrees ghosts the panorama: much lower PSNR.
    t, q = yaw_sweep
    tilt = np.array([np.cos(np.radians(1)), np.sin(np.radians(1)), 0, 0])
    tilted = np.stack([np.array([
        a[0] * tilt[0] - a[1] * tilt[1], a[0] * tilt[1] + a[1] * tilt[0], a[2] * tilt[0] + a[3] * tilt[1],
        a[3] * tilt[0] - a[2] * tilt[1]]) for a in q])
    worse = orientrack.covered_psnr(orientrack.stitch(camera, (t, tilted), width_px=1024), world_path)
    assert worse["psnr_db"] < psnr["psnr_db"] - 5.0
    # That tilt turns with the body (q * tilt); one of the world (tilt * q) is a constant rotation
    # of the whole panorama: it too scores badly as stitched, and the aligned PSNR takes it out.
    turned = np.stack([np.array([
        tilt[0] * a[0] - tilt[1] * a[1], tilt[0] * a[1] + tilt[1] * a[0], tilt[0] * a[2] - tilt[1] * a[3],
        tilt[0] * a[3] + tilt[1] * a[2]]) for a in q])
    world_turned = orientrack.covered_psnr(orientrack.stitch(camera, (t, turned), width_px=1024), world_path)
    assert world_turned["psnr_db"] < psnr["psnr_db"] - 5.0
    # (resampled once more at the turn: 37.5 dB against 42.7 measured)
    assert world_turned["psnr_aligned_db"] > max(35.0, world_turned["psnr_db"] + 10.0)
    assert worse["psnr_aligned_db"] < psnr["psnr_db"] - 5.0  # ghosting stays


def test_stitch_equals_the_cli(tmp_path, world_path, yaw_sweep, rendered):
    camera, _ = rendered
    orientrack.save_camera(tmp_path / "cam.p", camera)
    orientrack.save_trajectory(tmp_path / "sweep.csv", yaw_sweep)
    line = run_tool("stitch_panorama", f"--cam={tmp_path / 'cam.p'}", f"--trajectory={tmp_path / 'sweep.csv'}",
                    f"--out={tmp_path / 'pano.png'}", "--width_px=1024", "--blend=multiband",
                    f"--reference={world_path}")
    cli = json.loads(line)
    panorama, report = orientrack.stitch(orientrack.load_camera(tmp_path / "cam.p"), tmp_path / "sweep.csv",
                                         width_px=1024, blend="multiband", return_report=True)
    psnr = orientrack.covered_psnr(panorama, world_path)
    assert psnr["psnr_db"] == pytest.approx(cli["psnr_db"], abs=1e-9)
    assert psnr["covered_pixels"] == cli["psnr_covered_pixels"]
    assert psnr["psnr_aligned_db"] == pytest.approx(cli["psnr_aligned_db"], abs=1e-9)
    assert psnr["psnr_aligned_db"] >= psnr["psnr_db"]
    assert list(psnr["alignment_rotation_deg"]) == pytest.approx(cli["alignment_rotation_deg"], abs=1e-12)
    # One writer of the report (stitch/report_json.h): the CLI's keys are the report's, in the
    # same order, plus the names of its files; every value but the wall times is the same.
    assert [key for key in cli if key not in STITCH_CLI_FILE_KEYS] == list(report)
    assert set(cli) - set(report) == STITCH_CLI_FILE_KEYS
    for key, value in report.items():
        if key not in TIMING_KEYS:
            assert value == cli[key], key
    assert report["frames"] == report["frames_used"] == len(camera)


def test_cylindrical_and_skipped_frames(rendered, yaw_sweep):
    camera, _ = rendered
    t, q = yaw_sweep
    panorama = orientrack.stitch(camera, (t, q), width_px=512, projection="cylindrical",
                                 cylindrical_max_elevation_deg=30)
    assert panorama.shape[1] == 512 and panorama.shape[0] < 256
    with pytest.warns(RuntimeWarning, match="frames lie outside the trajectory"):
        _, report = orientrack.stitch(camera, (t[:200], q[:200]), width_px=512, return_report=True)
    assert 0 < report["frames_skipped"] < len(camera)
    assert report["skipped_frames"] == list(range(len(camera) - report["frames_skipped"], len(camera)))


def test_excluded_frames(rendered, yaw_sweep):
    camera, _ = rendered
    _, report = orientrack.stitch(camera, yaw_sweep, width_px=512, exclude_frames=[0, 5, 5],
                                  return_report=True)
    assert report["frames_excluded"] == 2 and report["frames_used"] == len(camera) - 2
    assert report["frames_skipped"] == 0
    with pytest.raises(ValueError, match=r"exclude_frames\[0\]=21: must be in \[0, 20\]"):
        orientrack.stitch(camera, yaw_sweep, width_px=512, exclude_frames=[21])
    with pytest.raises(ValueError, match=r"exclude_frames\[1\]=-1: must be in \[0, 20\]"):
        orientrack.stitch(camera, yaw_sweep, width_px=512, exclude_frames=[2, -1])
    with pytest.raises(ValueError, match="exclude_frames=3: must be a sequence of frame indices"):
        orientrack.stitch(camera, yaw_sweep, width_px=512, exclude_frames=3)
    with pytest.raises(ValueError, match="all 21 frames are excluded"):
        orientrack.stitch(camera, yaw_sweep, width_px=512, exclude_frames=range(21))


@pytest.mark.parametrize(
    "keywords, message",
    [
        ({"width_px": 1001}, "width_px=1001: must be even"),
        ({"width_px": 1.5}, r"width_px=1.5: must be an integer"),
        ({"projection": "fisheye"}, "projection=fisheye: must be equirectangular or cylindrical"),
        ({"blend": "max"}, "blend=max: must be average, feather or multiband"),
        ({"multiband_num_bands": 0, "blend": "multiband"}, "multiband_num_bands=0"),
        ({"hfov_deg": 0}, r"hfov_deg=0: must be in \(0, 180\)"),
    ],
)
def test_stitch_option_errors(rendered, yaw_sweep, keywords, message):
    camera, _ = rendered
    with pytest.raises(ValueError, match=message):
        orientrack.stitch(camera, yaw_sweep, **keywords)


def test_stitch_and_render_input_errors(rendered, yaw_sweep, world_path):
    camera, _ = rendered
    with pytest.raises(ValueError, match="none of the 21 frames lies within the trajectory"):
        orientrack.stitch(camera, (yaw_sweep[0] + 100.0, yaw_sweep[1]), width_px=256)
    with pytest.raises(ValueError, match="4 x 4 is not an equirectangular"):
        orientrack.render_camera_frames(np.zeros((4, 4, 3), np.uint8), yaw_sweep)
    with pytest.raises(ValueError, match=r"expected a uint8 array \(rows, cols, 3\)"):
        orientrack.render_camera_frames(np.zeros((4, 8), np.uint8), yaw_sweep)
    with pytest.raises(ValueError, match="needs at least two samples"):
        orientrack.render_camera_frames(world_path, (yaw_sweep[0][:1], yaw_sweep[1][:1]))
    with pytest.raises(ValueError, match="rate_hz"):
        orientrack.render_camera_frames(world_path, yaw_sweep, rate_hz=-1)
    with pytest.raises(ValueError, match="is not a equirectangular panorama"):
        orientrack.covered_psnr(np.zeros((100, 256, 4), np.uint8), world_path)
    with pytest.raises(FileNotFoundError, match="missing.jpg"):
        orientrack.render_camera_frames("missing.jpg", yaw_sweep)
