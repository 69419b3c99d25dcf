"""solve() and evaluate() give what solve_trajectory and evaluate_trajectory give."""

import json
import warnings

import numpy as np
import pytest

import orientrack
from conftest import angle_between_rad, course_file, run_tool

# Keys of summary.json that are wall times, not results.
TIMING_KEYS = {"solve_time_s", "us_per_sample", "iteration_time_s", "uncertainty_time_s",
               "imu_only_solve_time_s", "vision_features_s", "vision_matching_s",
               "vision_solve_time_s", "consistency_check_s"}


def cli_solve(tmp_path, imu_path, *flags):
    out, summary = tmp_path / "traj.csv", tmp_path / "summary.json"
    run_tool("solve_trajectory", f"--imu={imu_path}", f"--out={out}", f"--summary={summary}", "--quiet", *flags)
    return orientrack.load_trajectory(out), json.loads(summary.read_text()), out


@pytest.mark.parametrize(
    "flags, keywords",
    [
        ((), {}),
        (("--backend=ceres_dogleg", "--node_spacing_s=0.1", "--bias_knot_spacing_s=5"),
         {"backend": "ceres_dogleg", "node_spacing_s": 0.1, "bias_knot_spacing_s": 5}),
        (("--backend=pgd", "--pgd_iterations=5"), {"backend": "pgd", "pgd_iterations": 5}),
        (("--accel_model=direction", "--estimate_gyro_bias=false", "--max_num_iterations=20"),
         {"accel_model": "direction", "estimate_gyro_bias": False, "max_num_iterations": 20}),
    ],
    ids=["defaults", "dogleg", "pgd", "direction"],
)
def test_solve_equals_the_cli(tmp_path, imu1_path, flags, keywords):
    cli_trajectory, cli_summary, _ = cli_solve(tmp_path, imu1_path, *flags)
    solution = orientrack.solve(imu1_path, **keywords)
    assert solution.q_wxyz.shape == cli_trajectory.q_wxyz.shape
    # The CLI's CSV holds 9 decimals: times within 1e-6 s (Unix seconds), angles within 1e-6 rad.
    assert np.max(np.abs(solution.t - cli_trajectory.t)) < 1e-6
    assert np.max(angle_between_rad(solution.q_wxyz, cli_trajectory.q_wxyz)) <= 1e-6
    # The same summary.json: keys in the same order, every result equal.
    assert list(solution.summary) == list(cli_summary)
    for key, value in cli_summary.items():
        if key not in TIMING_KEYS:
            assert solution.summary[key] == value, key
    assert solution.summary["iterations"] > 0


def test_uncertainty_equals_the_cli(tmp_path, imu1_path):
    cli_trajectory, cli_summary, csv = cli_solve(tmp_path, imu1_path, "--uncertainty")
    assert csv.read_text().splitlines()[0] == "t,qw,qx,qy,qz,tilt_sigma_deg,heading_sigma_deg"
    solution = orientrack.solve(imu1_path, uncertainty=True)
    n = solution.t.shape[0]
    assert solution.tilt_sigma_deg.shape == (n,) and solution.heading_sigma_deg.shape == (n,)
    assert np.all(solution.tilt_sigma_deg > 0) and np.all(solution.heading_sigma_deg >= 0)
    assert solution.heading_sigma_deg[-1] > solution.heading_sigma_deg[0]
    assert list(solution.summary) == list(cli_summary)
    for key, value in cli_summary.items():
        if key in ("final_tilt_sigma_deg", "final_heading_sigma_deg"):
            # Vectorised sums in the factorisation may round differently with the buffers'
            # alignment: equal to the last few bits.
            assert solution.summary[key] == pytest.approx(value, rel=1e-9), key
        elif key not in TIMING_KEYS:
            assert solution.summary[key] == value, key
    assert solution.summary["final_heading_sigma_deg"] == pytest.approx(solution.heading_sigma_deg[-1])
    # The CSV's sigma columns are the solution's, to its 9 decimals.
    columns = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert np.max(np.abs(columns[:, 6] - solution.heading_sigma_deg)) < 1e-8
    plain = orientrack.solve(imu1_path)
    assert plain.tilt_sigma_deg is None and "final_heading_sigma_deg" not in plain.summary
    with pytest.raises(ValueError, match="uncertainty"):
        orientrack.solve(imu1_path, uncertainty="yes")


def test_evaluate_equals_the_cli(tmp_path, imu1_path, vicon1_path):
    _, _, csv = cli_solve(tmp_path, imu1_path)
    cli_scores = json.loads(run_tool("evaluate_trajectory", f"--trajectory={csv}", f"--truth={vicon1_path}"))
    truth = orientrack.load_truth(vicon1_path)
    # The same trajectory file: the same figures, exactly.
    assert orientrack.evaluate(orientrack.load_trajectory(csv), truth) == cli_scores
    assert orientrack.evaluate(str(csv), str(vicon1_path)) == cli_scores
    # The in-memory solution (not rounded to the CSV's 9 decimals): within 1e-6 deg.
    scores = orientrack.evaluate(orientrack.solve(imu1_path), truth)
    assert list(scores) == list(cli_scores)
    for key in ("samples", "truth_invalid"):
        assert scores[key] == cli_scores[key]
    for key, value in cli_scores.items():
        assert scores[key] == pytest.approx(value, abs=1e-6), key
    assert 0 < scores["total_deg"] < 5  # the README's figure for recording 1 is about 1 deg


def test_evaluate_series_and_truth_forms(recording1, vicon1_path):
    solution = orientrack.solve(recording1)
    truth = orientrack.load_truth(vicon1_path)
    scores, series = orientrack.evaluate(solution, truth, series=True)
    n = scores["samples"]
    for key in ("t", "total_error_deg", "inclination_error_deg", "heading_error_deg"):
        assert series[key].shape == (n,) and series[key].dtype == np.float64
    assert series["estimate_rpy_deg"].shape == (n, 3) and series["truth_rpy_deg"].shape == (n, 3)
    assert np.sqrt(np.mean(series["total_error_deg"] ** 2)) == pytest.approx(scores["total_deg"], rel=1e-9)
    # The truth as a trajectory (its valid samples, all scored) scores the same here: recording 1
    # has no invalid sample.
    assert scores["truth_invalid"] == 0
    as_trajectory = orientrack.evaluate((solution.t, solution.q_wxyz), (truth.t, truth.q_wxyz))
    assert as_trajectory["total_deg"] == pytest.approx(scores["total_deg"], abs=1e-12)
    # An estimate scored against itself has no error.
    self_scores = orientrack.evaluate(solution, solution)
    assert self_scores["raw_total_deg"] < 1e-6 and self_scores["samples"] == len(solution)


def test_evaluate_without_overlap_raises(recording1, vicon1_path):
    solution = orientrack.solve(recording1)
    shifted = (solution.t + 1e4, solution.q_wxyz)
    with pytest.raises(ValueError, match="time span"):
        orientrack.evaluate(shifted, orientrack.load_truth(vicon1_path))


def test_options_are_the_sensors_defaults_plus_the_keywords(recording1):
    generic = orientrack.estimator_options()
    ece = orientrack.estimator_options("ece276a")
    assert set(generic) == set(ece) and len(generic) >= 40
    assert generic["backend"] == "ceres_lm" and generic["node_spacing_s"] == 0.2
    assert ece["gyro_scale_prior_sigma"] == 0.05 and generic["gyro_scale_prior_sigma"] == 0.003
    no_rest = orientrack.estimator_options(rest_found=False)
    assert no_rest["bias_prior_sigma_rad_s"] == generic["no_rest_bias_prior_sigma_rad_s"]
    solution = orientrack.solve(recording1, node_spacing_s=0.25, max_num_iterations=30)
    assert recording1.sensor == "ece276a"
    assert solution.options == dict(ece, node_spacing_s=0.25, max_num_iterations=30)
    assert orientrack.solve(recording1, backend="pgd", pgd_iterations=1).options["cost_model"] == "report"


def test_not_converged_warns_as_the_cli(recording1):
    with pytest.warns(RuntimeWarning, match="not converged: .*raise max_num_iterations"):
        solution = orientrack.solve(recording1, max_num_iterations=1)
    assert solution.summary["converged"] is False
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert orientrack.solve(recording1).summary["converged"] is True


def test_vision_summary_equals_the_cli(tmp_path, recording1, vicon1_path, world_path):
    # 15 s of recording 1 as an SI CSV, frames rendered at 2 Hz along its VICON truth.
    n = 1500
    csv = tmp_path / "imu.csv"
    np.savetxt(csv, np.column_stack([recording1.t[:n], recording1.gyro_rad_s[:n], recording1.accel_m_s2[:n]]),
               delimiter=",", header="t,gx,gy,gz,ax,ay,az", comments="", fmt="%.17g")
    truth = orientrack.load_truth(vicon1_path)
    keep = truth.valid & (truth.t <= recording1.t[n - 1])
    camera = orientrack.render_camera_frames(world_path, (truth.t[keep], truth.q_wxyz[keep]), rate_hz=2)
    orientrack.save_camera(tmp_path / "cam.p", camera)
    summary_path = tmp_path / "summary.json"
    run_tool("solve_trajectory", f"--imu={csv}", f"--cam={tmp_path / 'cam.p'}", f"--out={tmp_path / 'traj.csv'}",
             f"--summary={summary_path}", "--quiet")
    cli_summary = json.loads(summary_path.read_text())
    solution = orientrack.solve(orientrack.load_imu(str(csv)), camera=orientrack.load_camera(str(tmp_path / "cam.p")))
    # One writer (estimator/solve_summary.h plus vision::AddToSolveSummary): the same keys in the
    # same order, every result equal. The joint solve runs Ceres on all cores, whose Schur
    # complement sums in thread order, and it stops once no node turns by more than
    # orientation_tolerance_rad (0.06 deg): two runs of the CLI itself (one thread or all, ASLR
    # on or off) end in one of two places 0.012 deg apart in the rig, 1e-6 rad/s in the bias. So
    # numbers match to the solver's tolerance and the iteration count within one; counts, flags
    # and names exactly.
    assert cli_summary["vision_used"] is True, cli_summary["vision_skipped_reason"]
    assert list(solution.summary) == list(cli_summary)
    for key, value in cli_summary.items():
        if key in TIMING_KEYS:
            continue
        if key in ("iterations", "iteration_costs"):
            size = (lambda v: v if isinstance(v, int) else len(v))
            assert abs(size(solution.summary[key]) - size(value)) <= 1, key
        else:
            # The si preset fits the gyro errors in the joint solve: between the two end points
            # its entries move by up to 1.2e-4 (2 of 13 runs here, under a loaded machine).
            atol = 0.05 if key.endswith("_deg") else 5e-4 if key.startswith("gyro_error") else 1e-4
            assert_same_json(solution.summary[key], value, key, atol)


def assert_same_json(mine, theirs, what, atol):
    """Equal JSON values: the same types and structure, floats within 2 % or atol."""
    assert type(mine) is type(theirs), what
    if isinstance(theirs, dict):
        assert list(mine) == list(theirs), what
        for key in theirs:
            assert_same_json(mine[key], theirs[key], f"{what}.{key}", atol)
    elif isinstance(theirs, list):
        assert len(mine) == len(theirs), what
        for k, (a, b) in enumerate(zip(mine, theirs)):
            assert_same_json(a, b, f"{what}[{k}]", atol)
    elif isinstance(theirs, float):
        assert mine == pytest.approx(theirs, rel=0.02, abs=atol), what
    else:
        assert mine == theirs, what


def first_20_s_with_frames(recording1, vicon1_path, world_path):
    """20 s of recording 1 and camera frames rendered at 3 Hz along its VICON truth."""
    n = 2000
    imu = orientrack.Recording.from_arrays(recording1.t[:n], recording1.gyro_rad_s[:n],
                                           recording1.accel_m_s2[:n], source="imuRaw1 (20 s)")
    truth = orientrack.load_truth(vicon1_path)
    keep = truth.valid & (truth.t <= imu.t[-1])
    return imu, orientrack.render_camera_frames(world_path, (truth.t[keep], truth.q_wxyz[keep]), rate_hz=3)


def test_repeated_frames_are_named_unless_the_check_is_off(recording1, vicon1_path, world_path):
    # 20 s of recording 1, frames at 3 Hz along its VICON truth; frames 36 and 37 (in the motion
    # after the 8 s rest) repeat 35.
    imu, rendered = first_20_s_with_frames(recording1, vicon1_path, world_path)
    frames = rendered.frames.copy()
    frames[36] = frames[35]
    frames[37] = frames[35]
    camera = orientrack.Camera.from_arrays(frames, rendered.t, source="frozen")
    checked = orientrack.solve(imu, camera=camera)
    faults = {d["frame"]: d["reason"] for d in checked.summary["frames_dropped"]
              if d["reason"].startswith("repeats") or d["reason"] == "inconsistent with the gyro"}
    assert faults == {36: "repeats frame 35", 37: "repeats frame 35"}
    assert checked.summary["frames_dropped_by_reason"]["repeats frame"] == 2
    assert not np.any(np.isin(rendered.t[[36, 37]], checked.camera_trajectory.t))
    # Stitched along the camera trajectory, the repeats would be slerped from their neighbours
    # and show frame 35's view there; exclude_frames leaves every dropped frame out.
    assert checked.frames_dropped == sorted(d["frame"] for d in checked.summary["frames_dropped"])
    assert {36, 37} <= set(checked.frames_dropped)
    psnr = {}
    for exclude in ([], checked.frames_dropped):
        panorama, report = orientrack.stitch(camera, checked.camera_trajectory, width_px=1024,
                                             exclude_frames=exclude, return_report=True)
        assert report["frames_excluded"] == len(exclude)
        psnr[len(exclude) > 0] = orientrack.covered_psnr(panorama, world_path)["psnr_aligned_db"]
    print(f"repeats stitched: {psnr[False]:.2f} dB, excluded: {psnr[True]:.2f} dB")
    assert psnr[True] > psnr[False]
    unchecked = orientrack.solve(imu, camera=camera, vision_check_consistency=False)
    assert not any(d["reason"].startswith("repeats") for d in unchecked.summary["frames_dropped"])
    assert unchecked.summary["consistency_check_s"] == 0
    with pytest.raises(ValueError, match="vision_check_consistency"):
        orientrack.solve(imu, camera=camera, vision_check_consistency="no")


def test_frames_without_corners_are_aligned_from_their_pixels(recording1, vicon1_path, world_path):
    # 20 s of recording 1, frames at 3 Hz; frame 40's contrast cut to a tenth: no corner passes,
    # its grey levels still vary.
    imu, rendered = first_20_s_with_frames(recording1, vicon1_path, world_path)
    frames = rendered.frames.copy()
    frames[40] = (frames[40].astype(np.float64) * 0.1 + 115).astype(np.uint8)
    camera = orientrack.Camera.from_arrays(frames, rendered.t, source="plain frame")
    without = orientrack.solve(imu, camera=camera, vision_photometric_pairs=False)
    assert without.summary["photometric_pairs"] == 0
    assert 40 in {d["frame"] for d in without.summary["frames_dropped"]}
    aligned = orientrack.solve(imu, camera=camera)
    assert aligned.summary["photometric_pairs"] >= 1
    assert 40 not in {d["frame"] for d in aligned.summary["frames_dropped"]}
    assert np.any(np.isclose(aligned.camera_trajectory.t, rendered.t[40]))
    with pytest.raises(ValueError, match="vision_photometric_pairs"):
        orientrack.solve(imu, camera=camera, vision_photometric_pairs="yes")
    # The exposure's motion blur modelled (the frames are sharp: a 1 ms exposure changes nothing
    # a pair needs); an exposure of a second or more is refused, naming the keyword.
    blurred = orientrack.solve(imu, camera=camera, cam_exposure_s=0.001)
    assert 40 not in {d["frame"] for d in blurred.summary["frames_dropped"]}
    with pytest.raises(ValueError, match=r"cam_exposure_s=1\.5: must be in \[0, 1\)"):
        orientrack.solve(imu, camera=camera, cam_exposure_s=1.5)


def test_vision_aided_solve_on_rendered_frames(recording1, vicon1_path, world_path):
    # 20 s of recording 1 and camera frames rendered at 3 Hz along its VICON truth.
    imu, camera = first_20_s_with_frames(recording1, vicon1_path, world_path)
    truth = orientrack.load_truth(vicon1_path)
    imu_only = orientrack.solve(imu)
    with_camera = orientrack.solve(imu, camera=camera, camera_rotation_sigma_deg=5.0)
    summary = with_camera.summary
    assert summary["vision_used"] is True, summary["vision_skipped_reason"]
    assert summary["cam"] == camera.source and summary["frames"] == len(camera)
    assert "vision_solve_time_s" in summary and summary["frames_used"] >= len(camera) - 2
    cam_t = with_camera.camera_trajectory.t
    assert len(cam_t) == summary["frames_used"] and np.all(np.isin(cam_t, camera.t))
    assert with_camera.q_body_camera_wxyz.shape == (4,)
    # Rendered with the camera on the body: the rig rotation stays within a few degrees of none.
    assert np.linalg.norm(summary["camera_body_rotation_deg"]) < 3.0
    assert abs(with_camera.camera_time_offset_s) < 0.05
    # The frames make the solve better than the IMU's alone.
    assert orientrack.evaluate(with_camera, truth)["total_deg"] < orientrack.evaluate(imu_only, truth)["total_deg"]
    assert imu_only.camera_trajectory is None
    # The start from the pairs searched the offset; from the IMU-only start there is no search, and
    # the joint solve still ends near the same offset.
    assert summary["camera_time_offset_search_s"] != 0.0
    from_imu = orientrack.solve(imu, camera=camera, vision_start_from_pairs=False)
    assert from_imu.summary["camera_time_offset_search_s"] == 0.0
    assert abs(from_imu.camera_time_offset_s - with_camera.camera_time_offset_s) < 0.005


def test_simulate_imu_matches_the_tool_and_solves(tmp_path):
    vicon = course_file("viconRot1.p")
    options = dict(gyro_noise_rad_s_sqrt_hz=0.002, accel_noise_m_s2_sqrt_hz=0.02,
                   gyro_bias_rad_s=(0.004, -0.008, 0.003), seed=7)
    recording = orientrack.simulate_imu(vicon, 100.0, **options)
    csv = tmp_path / "imu.csv"
    run_tool("simulate_imu", f"--trajectory={vicon}", f"--out={csv}", "--rate_hz=100", "--seed=7",
             "--gyro_noise_rad_s_sqrt_hz=0.002", "--accel_noise_m_s2_sqrt_hz=0.02",
             "--gyro_bias_rad_s=0.004,-0.008,0.003")
    from_tool = orientrack.load_imu(csv)
    assert len(from_tool) == len(recording)
    # The CSV holds 12 significant digits.
    assert np.allclose(from_tool.t, recording.t, atol=1e-8, rtol=0)
    assert np.allclose(from_tool.gyro_rad_s, recording.gyro_rad_s, atol=1e-9)
    scores = orientrack.evaluate(orientrack.solve(recording), vicon)
    assert scores["inclination_deg"] < 1.0  # exact axes: tilt is the accelerometer's
    with pytest.raises(ValueError, match="gyro_noise_rad_s_sqrt_hz"):
        orientrack.simulate_imu(vicon, gyro_noise_rad_s_sqrt_hz=-1.0)
