"""OnlineEstimator gives what solve_trajectory --online gives, a sample or a chunk at a time."""

import numpy as np
import pytest

import orientrack
from conftest import angle_between_rad, course_file, run_tool


def test_online_equals_the_cli_and_chunks_do_not_matter(tmp_path):
    path = course_file("imuRaw1.p")
    out = tmp_path / "online.csv"
    run_tool("solve_trajectory", "--online", "--lag_s=1", f"--imu={path}", f"--out={out}", "--quiet")
    cli = orientrack.load_trajectory(out)
    rec = orientrack.load_imu(path)
    whole = orientrack.OnlineEstimator(sensor=rec.sensor, lag_s=1.0, rest_found=True)
    first = whole.add(rec.t, rec.gyro_rad_s, rec.accel_m_s2)
    rest = whole.finish()
    assert len(first) + len(rest) == len(rec)
    assert 0 < len(first) < len(rec)  # rows come 1 s late, the last second at finish()
    q = np.vstack([first.q_wxyz, rest.q_wxyz])
    # solve_trajectory writes 9 decimals.
    assert np.max(angle_between_rad(q, cli.q_wxyz)) < 1e-7
    # One sample at a time: the same rows.
    single = orientrack.OnlineEstimator(sensor=rec.sensor, lag_s=1.0, rest_found=True)
    rows = []
    for i in range(0, 3000):
        out_rows = single.add(rec.t[i], rec.gyro_rad_s[i], rec.accel_m_s2[i])
        rows.extend(out_rows.q_wxyz)
    assert len(rows) > 2000
    # The same arithmetic; only Eigen's vectorisation may round differently with other buffers.
    assert np.max(angle_between_rad(np.array(rows), q[: len(rows)])) < 1e-9
    t, q_now = single.current()
    assert t == rec.t[2999] and q_now.shape == (1, 4)
    stats = single.stats
    assert stats["samples"] == 3000 and stats["updates"] > 0 and stats["update_p99_ms"] > 0


def test_online_errors_name_the_sample_and_keyword():
    est = orientrack.OnlineEstimator()
    assert est.current() is None
    est.add(0.0, [0, 0, 0], [0, 0, 9.8])
    est.add(0.01, [0, 0, 0], [0, 0, 9.8])
    est.add(0.01, [0, 0, 0], [0, 0, 9.8])
    assert est.stats["duplicates_dropped"] == 1
    with pytest.raises(ValueError, match="time goes backwards at sample 3"):
        est.add(0.005, [0, 0, 0], [0, 0, 9.8])
    with pytest.raises(ValueError, match="lag_s"):
        orientrack.OnlineEstimator(lag_s=-1)
    with pytest.raises(ValueError, match="unknown keyword"):
        orientrack.OnlineEstimator(node_spacing=0.1)
    with pytest.raises(ValueError, match="gyro_rad_s"):
        orientrack.OnlineEstimator().add([0.0, 0.01], [[0, 0, 0]], [[0, 0, 9.8], [0, 0, 9.8]])
    # A rate beyond any gyro's range is refused naming the sample (the solver cannot take it).
    with pytest.raises(ValueError, match=r"sample 1: gx 1e\+300 rad/s is beyond any gyro's range"):
        est = orientrack.OnlineEstimator()
        est.add(0.0, [0, 0, 0], [0, 0, 9.8])
        est.add(0.01, [1e300, 0, 0], [0, 0, 9.8])


def test_add_from_two_threads_takes_turns_chunk_by_chunk():
    # add() releases the GIL: two threads adding a chunk each to one estimator take turns, whole
    # chunks (unlocked, a sample of the later chunk got between two of the earlier one's). The
    # chunk added first wins; the other, if it is the earlier half, goes back in time at its
    # first sample, never in the middle.
    import threading

    recording = orientrack.load_imu(course_file("imuRaw1.p"))
    t, gyro, accel = recording.t, recording.gyro_rad_s, recording.accel_m_s2
    for _ in range(5):
        estimator = orientrack.OnlineEstimator(sensor="ece276a")
        errors = []

        def feed(begin, end):
            try:
                estimator.add(t[begin:end], gyro[begin:end], accel[begin:end])
            except ValueError as error:
                errors.append(str(error))

        threads = [threading.Thread(target=feed, args=(0, 2500)),
                   threading.Thread(target=feed, args=(2500, 5000)),
                   threading.Thread(target=lambda: [estimator.stats for _ in range(500)])]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        assert errors == [] or (len(errors) == 1 and "backwards at sample 2500 " in errors[0]), errors
