"""The GIL is released during solves, stitches and renders; Ctrl-C (SIGINT) interrupts them."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import orientrack


def interrupted_after(seconds, work):
    """Runs work() while a timer sends SIGINT to this process after `seconds`; returns the time
    until KeyboardInterrupt. The work must take far longer than `seconds` uninterrupted (a signal
    arriving after it returned would interrupt the test run itself)."""
    timer = threading.Timer(seconds, os.kill, args=(os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            work()
    finally:
        timer.cancel()
    return time.monotonic() - start


def test_ctrl_c_interrupts_a_long_solve(recording1):
    # 10^6 pgd iterations would take about an hour.
    elapsed = interrupted_after(0.3, lambda: orientrack.solve(recording1, backend="pgd", pgd_iterations=10**6))
    assert elapsed < 3.0
    # The module is usable afterwards, and a signal handler that does not raise cancels nothing.
    assert orientrack.solve(recording1, backend="pgd", pgd_iterations=2).summary["iterations"] == 2


def test_a_handler_that_does_not_raise_does_not_cancel(recording1):
    calls = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: calls.append(signum))
    try:
        timer = threading.Timer(0.05, os.kill, args=(os.getpid(), signal.SIGINT))
        timer.start()
        solution = orientrack.solve(recording1, backend="pgd", pgd_iterations=60)
        timer.join()
    finally:
        signal.signal(signal.SIGINT, previous)
    assert calls == [signal.SIGINT] and solution.summary["iterations"] == 60


def test_ctrl_c_interrupts_a_long_stitch(yaw_sweep):
    t, q = yaw_sweep
    # Small frames of a wide camera: each covers much of the panorama (about 20 s uninterrupted).
    frames = np.random.default_rng(2).integers(0, 256, size=(1000, 60, 80, 3), dtype=np.uint8)
    camera = orientrack.Camera.from_arrays(frames, np.linspace(0.0, 4.0, 1000))
    elapsed = interrupted_after(
        0.3, lambda: orientrack.stitch(camera, (t, q), width_px=4096, num_threads=1, hfov_deg=150, vfov_deg=120))
    assert elapsed < 5.0


def test_ctrl_c_interrupts_a_long_render(world_path, yaw_sweep):
    t, q = yaw_sweep
    # 600 frames, about 7 s uninterrupted.
    elapsed = interrupted_after(0.3, lambda: orientrack.render_camera_frames(world_path, (t, q), rate_hz=150))
    assert elapsed < 3.0


def test_the_gil_is_released_while_solving(recording1):
    # A Python thread keeps running while another solves.
    result = {}
    solver = threading.Thread(
        target=lambda: result.update(solution=orientrack.solve(recording1, backend="pgd", pgd_iterations=150)))
    ticks = 0
    solver.start()
    start = time.monotonic()
    while solver.is_alive():
        ticks += 1
    elapsed = time.monotonic() - start
    solver.join()
    assert result["solution"].summary["iterations"] == 150
    assert elapsed > 0.1 and ticks > 10000 * elapsed  # with the GIL held, the loop would not run
