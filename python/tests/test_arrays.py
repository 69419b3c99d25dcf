"""numpy in and out: shapes, dtypes, round trips through from_arrays and the writers."""

import pickle

import numpy as np
import pytest

import orientrack
from conftest import SHARED_DATA_DIR, angle_between_rad


def test_recording_arrays(recording1):
    n = len(recording1)
    assert n > 5000 and recording1.sensor == "ece276a" and recording1.rest_found
    for name, shape in [("t", (n,)), ("gyro_rad_s", (n, 3)), ("accel_m_s2", (n, 3)), ("accel_g", (n, 3)),
                        ("gyro_zero_rate_level_rad_s", (3,)), ("gravity_imu_g", (3,))]:
        array = getattr(recording1, name)
        assert array.shape == shape and array.dtype == np.float64, name
    assert np.all(np.diff(recording1.t) > 0)
    np.testing.assert_allclose(recording1.accel_m_s2, recording1.accel_g * 9.80665, rtol=1e-15)
    # At rest at the start, level: about +1 g on z, and no rate once the zero-rate level is removed.
    start = recording1.t < recording1.t[0] + recording1.static_period_s
    assert np.linalg.norm(recording1.accel_g[start].mean(axis=0) - [0, 0, 1]) < 0.05
    assert np.abs(recording1.gyro_rad_s[start].mean(axis=0)).max() < 1e-3
    assert recording1.static_period_s > 1 and 0.005 < recording1.median_dt_s < 0.02


def test_from_arrays_is_the_csv_path(tmp_path, recording1):
    # The same numbers through from_arrays and through an IMU CSV file: the same recording and
    # the same solve.
    t, gyro, accel = recording1.t, recording1.gyro_rad_s, recording1.accel_m_s2
    csv = tmp_path / "imu.csv"
    np.savetxt(csv, np.column_stack([t, gyro, accel]), delimiter=",", fmt="%.17g",
               header="t,gx,gy,gz,ax,ay,az", comments="")
    from_file = orientrack.load_imu(csv)
    from_arrays = orientrack.Recording.from_arrays(t, gyro, accel, source=str(csv))
    assert from_arrays.sensor == from_file.sensor == "si"
    for name in ("t", "gyro_rad_s", "accel_g"):
        np.testing.assert_array_equal(getattr(from_arrays, name), getattr(from_file, name))
    a, b = orientrack.solve(from_arrays), orientrack.solve(from_file)
    np.testing.assert_array_equal(a.q_wxyz, b.q_wxyz)
    assert a.summary["imu"] == str(csv) and a.summary["final_cost"] == b.summary["final_cost"]


def test_from_arrays_round_trip_and_solution_shapes(recording1):
    n = 3000
    t = recording1.t[:n] - recording1.t[0]
    gyro = recording1.gyro_rad_s[:n] + [0.01, -0.02, 0.03]  # a constant offset: calibration removes it
    accel = recording1.accel_m_s2[:n]
    rec = orientrack.Recording.from_arrays(list(t), gyro.tolist(), accel.astype(np.float32))
    assert rec.source == "arrays" and len(rec) == n and rec.duplicates_dropped == 0
    np.testing.assert_array_equal(rec.t, t)
    np.testing.assert_allclose(rec.gyro_zero_rate_level_rad_s, [0.01, -0.02, 0.03], atol=2e-3)
    np.testing.assert_allclose(rec.gyro_rad_s, gyro - rec.gyro_zero_rate_level_rad_s, atol=1e-15)
    np.testing.assert_allclose(rec.accel_m_s2, accel.astype(np.float32), rtol=1e-12)
    solution = orientrack.solve(rec)
    assert solution.t.shape == (n,) and solution.q_wxyz.shape == (n, 4)
    assert solution.q_wxyz.dtype == np.float64 and len(solution) == n
    np.testing.assert_array_equal(solution.t, rec.t)
    np.testing.assert_allclose(np.linalg.norm(solution.q_wxyz, axis=1), 1.0, atol=1e-12)


def test_duplicates_are_dropped_and_counted(recording1):
    t = recording1.t[:1000].copy()
    t[500] = t[499]
    rec = orientrack.Recording.from_arrays(t, recording1.gyro_rad_s[:1000], recording1.accel_m_s2[:1000])
    assert len(rec) == 999 and rec.duplicates_dropped == 1 and rec.samples_in == 1000


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda t, g, a: (t[:-1], g, a), r"gyro_rad_s: expected shape \(N, 3\) with N = 999"),
        (lambda t, g, a: (t, g[:, :2], a), r"gyro_rad_s: expected shape \(N, 3\)"),
        (lambda t, g, a: (t.reshape(-1, 1), g, a), r"t: expected shape \(N,\), got \(1000, 1\)"),
        (lambda t, g, a: (t, g, np.where(np.arange(1000)[:, None] == 7, np.nan, a)), "sample 7: accel is not finite"),
        (lambda t, g, a: (t[::-1].copy(), g, a), "time goes backwards"),
        (lambda t, g, a: (t * 1000, g, a), "milliseconds"),
        (lambda t, g, a: (t, np.degrees(g) * 20, a), "deg/s"),
        (lambda t, g, a: (t[:5], g[:5], a[:5]), "only 5 samples"),
        (lambda t, g, a: (t[:0], g[:0], a[:0]), "no samples"),
        (lambda t, g, a: (["a"] * 1000, g, a), "expected an array of numbers"),
    ],
)
def test_from_arrays_refuses_bad_data(recording1, change, message):
    t, g, a = change(recording1.t[:1000].copy(), recording1.gyro_rad_s[:1000], recording1.accel_m_s2[:1000])
    with pytest.raises(ValueError, match=message):
        orientrack.Recording.from_arrays(t, g, a)


def test_trajectory_arrays_and_csv_round_trip(tmp_path, recording1):
    solution = orientrack.solve(recording1)
    csv = tmp_path / "traj.csv"
    orientrack.save_trajectory(csv, solution)
    back = orientrack.load_trajectory(csv)
    assert np.max(np.abs(back.t - solution.t)) < 1e-6
    assert np.max(angle_between_rad(back.q_wxyz, solution.q_wxyz)) < 1e-8
    # from_arrays normalises; q and -q are the same rotation.
    trajectory = orientrack.Trajectory.from_arrays(solution.t, -2.0 * solution.q_wxyz)
    np.testing.assert_allclose(trajectory.q_wxyz, -solution.q_wxyz, atol=1e-15)
    orientrack.save_trajectory(tmp_path / "euler.csv", trajectory, format="euler_zyx_deg")
    assert (tmp_path / "euler.csv").read_text().startswith("t,roll_deg,pitch_deg,yaw_deg\n")
    with pytest.raises(ValueError, match="format=nope: must be quaternion"):
        orientrack.save_trajectory(tmp_path / "x.csv", trajectory, format="nope")
    with pytest.raises(OSError, match="no_such_folder"):
        orientrack.save_trajectory(tmp_path / "no_such_folder" / "x.csv", trajectory)


@pytest.mark.parametrize(
    "t, q, message",
    [
        ([0, 1, 1], [[1, 0, 0, 0]] * 3, r"t\[2\] = 1.000000000 s is not after t\[1\]"),
        ([0, 1], [[1, 0, 0, 0], [0, 0, 0, 0]], r"q_wxyz\[1\] is not a rotation"),
        ([0, 1], [[1, 0, 0, 0], [np.nan, 0, 0, 0]], r"q_wxyz\[1\] is not a rotation"),
        ([0, np.inf], [[1, 0, 0, 0]] * 2, r"t\[1\] is not finite"),
        ([0, 1], [[1, 0, 0]] * 2, r"q_wxyz: expected shape \(N, 4\) with N = 2"),
        ([], np.zeros((0, 4)), "no samples"),
    ],
)
def test_trajectory_from_arrays_refuses_bad_data(t, q, message):
    with pytest.raises(ValueError, match=message):
        orientrack.Trajectory.from_arrays(t, q)


def test_truth_arrays(vicon1_path):
    truth = orientrack.load_truth(vicon1_path)
    n = len(truth)
    assert truth.t.shape == (n,) and truth.q_wxyz.shape == (n, 4)
    assert truth.valid.dtype == np.bool_ and truth.valid.all() and np.array_equal(truth.scored, truth.valid)
    # The file's rotation matrices and the quaternions describe the same rotations.
    rots = orientrack.load_pickle(vicon1_path)["rots"]
    w, x, y, z = truth.q_wxyz[100]
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    np.testing.assert_allclose(r, rots[:, :, 100], atol=1e-3)


def test_invalid_truth_samples_are_flagged():
    path = SHARED_DATA_DIR / "ece276a" / "viconRot6.p"
    if not path.is_file():
        pytest.skip(f"{path}: missing")
    truth = orientrack.load_truth(path)
    assert 0 < (~truth.valid).sum() < len(truth) / 2
    assert np.all(truth.q_wxyz[~truth.valid] == [1, 0, 0, 0])
    trajectory = orientrack.Trajectory._from_truth(truth)
    assert len(trajectory) == truth.valid.sum()


def test_pickle_reader_matches_the_layouts():
    variants = SHARED_DATA_DIR / "pickle_variants"
    if not variants.is_dir():
        pytest.skip(f"{variants}: missing")
    original = orientrack.load_pickle(SHARED_DATA_DIR / "ece276a" / "imuRaw1.p")
    assert original["vals"].dtype == np.uint16 and original["vals"].shape[0] == 6
    assert original["vals"].flags["F_CONTIGUOUS"] and original["ts"].dtype == np.float64
    for name in ("imuRaw1_protocol2.p", "imuRaw1_protocol4.p", "imuRaw1_protocol5.p"):
        arrays = orientrack.load_pickle(variants / name)
        for key in ("vals", "ts"):
            np.testing.assert_array_equal(arrays[key], original[key], err_msg=f"{name} {key}")
    bare = orientrack.load_pickle(variants / "viconRot1_ts_bare_array_protocol4.p")
    assert list(bare) == [""]
    np.testing.assert_array_equal(bare[""].ravel(), orientrack.load_pickle(SHARED_DATA_DIR / "ece276a" / "viconRot1.p")["ts"].ravel())
    # The bytes of a pickle Python itself wrote (values of other types are skipped).
    data = pickle.dumps({"a": np.arange(6, dtype=np.int16).reshape(2, 3), "b": 2.5, "s": "text"}, protocol=4)
    arrays = orientrack.loads_pickle(data)
    assert set(arrays) == {"a", "b"}
    np.testing.assert_array_equal(arrays["a"], np.arange(6).reshape(2, 3))
    assert arrays["a"].dtype == np.int16 and arrays["b"].shape == () and arrays["b"] == 2.5
    # Keys as Python 3 reads them: str keys as UTF-8, Python 2 byte-string keys as latin-1.
    assert list(orientrack.loads_pickle(pickle.dumps({"\u00e9t\u00e9": 1.0}, protocol=4))) == ["\u00e9t\u00e9"]
    assert list(orientrack.loads_pickle(b"(dp0\nS'\xff\xfe'\np1\nI1\ns.")) == ["\u00ff\u00fe"]


def test_a_pickle_without_memo_is_a_pickle(tmp_path):
    # pickletools.optimize drops the memo puts nothing reads: the file opens "(dV" (MARK DICT).
    import pickletools
    arrays = {"vals": np.arange(12, dtype=np.uint16).reshape(6, 2), "ts": np.array([[0.0, 0.01]])}
    data = pickletools.optimize(pickle.dumps(arrays, protocol=0))
    assert data.startswith(b"(dV")
    path = tmp_path / "optimized.p"
    path.write_bytes(data)
    loaded = orientrack.load_pickle(path)
    for key, value in arrays.items():
        np.testing.assert_array_equal(loaded[key], value)


def test_camera_arrays_and_files_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    frames = rng.integers(0, 256, size=(5, 24, 32, 3), dtype=np.uint8)
    t = np.arange(5) * 0.1 + 100.0
    camera = orientrack.Camera.from_arrays(frames, t)
    assert (len(camera), camera.rows, camera.cols) == (5, 24, 32)
    view = camera.frames
    assert view.shape == (5, 24, 32, 3) and view.dtype == np.uint8 and not view.flags["WRITEABLE"]
    np.testing.assert_array_equal(view, frames)
    np.testing.assert_array_equal(camera.t, t)
    with pytest.raises(ValueError):
        view[0, 0, 0, 0] = 1
    # The view keeps the recording alive.
    del camera
    np.testing.assert_array_equal(view, frames)
    # A camN.p pickle in the course's layout, which Python's pickle reads back.
    camera = orientrack.Camera.from_arrays(frames, t)
    orientrack.save_camera(tmp_path / "cam.p", camera)
    with open(tmp_path / "cam.p", "rb") as f:
        course = pickle.load(f)  # our own file: trusted
    assert course["cam"].shape == (24, 32, 3, 5)
    np.testing.assert_array_equal(np.moveaxis(course["cam"], -1, 0), frames)
    np.testing.assert_array_equal(np.ravel(course["ts"]), t)
    orientrack.save_camera(str(tmp_path / "folder") + "/", camera)  # PNGs and timestamps.csv
    assert (tmp_path / "folder" / "timestamps.csv").is_file()
    for path in (tmp_path / "cam.p", tmp_path / "folder"):
        back = orientrack.load_camera(path)
        np.testing.assert_array_equal(back.frames, frames)
        np.testing.assert_allclose(back.t, t, atol=1e-9)
    # A video and its timestamps: lossy pixels, the same shape and times.
    orientrack.save_camera(tmp_path / "clip.avi", camera)
    video = orientrack.load_camera(tmp_path / "clip.avi", timestamps=tmp_path / "clip.csv")
    assert video.frames.shape == frames.shape
    np.testing.assert_allclose(video.t, t, atol=1e-9)
    with pytest.raises(ValueError, match="a video needs its frames' timestamps"):
        orientrack.load_camera(tmp_path / "clip.avi")
    with pytest.raises(ValueError, match="expected uint8"):
        orientrack.Camera.from_arrays(frames.astype(np.float64), t)
    with pytest.raises(ValueError, match="expected 5 timestamps"):
        orientrack.Camera.from_arrays(frames, t[:4])
    with pytest.raises(ValueError, match="timestamp of frame 2 is not finite"):
        orientrack.Camera.from_arrays(frames, np.where(np.arange(5) == 2, np.nan, t))
    # Frames in order, each once, as in a frame list (reversed, the vision solve's camera
    # trajectory went backwards in time).
    with pytest.raises(ValueError, match="timestamp of frame 1 is not after the previous"):
        orientrack.Camera.from_arrays(frames[::-1], t[::-1])
    with pytest.raises(ValueError, match="timestamp of frame 3 is not after the previous"):
        orientrack.Camera.from_arrays(frames, np.where(np.arange(5) == 3, t[2], t))


def test_repair_late_stamps_puts_late_stamps_back_and_leaves_the_rest():
    t = 50.0 + 0.01 * np.arange(100)
    q = np.tile([1.0, 0.0, 0.0, 0.0], (100, 1))
    late = t.copy()
    late[[30, 31, 70]] += [0.012, 0.004, 0.009]  # a logger that stamped them when they arrived
    trajectory = orientrack.Trajectory.from_arrays(late, q, source="late")
    repaired, moved = trajectory.repair_late_stamps()
    assert moved == 3
    np.testing.assert_allclose(repaired.t, t, atol=1e-9)
    np.testing.assert_array_equal(trajectory.t, late)  # the original is left as it was
    np.testing.assert_array_equal(repaired.q_wxyz, q)
    regular, moved = orientrack.Trajectory.from_arrays(t, q, source="regular").repair_late_stamps()
    assert moved == 0
    np.testing.assert_array_equal(regular.t, t)
