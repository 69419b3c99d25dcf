"""Bad files and bad options become Python exceptions with the tools' one-line messages; nothing
crashes the interpreter and no pickle's code runs."""

import os
import re

import numpy as np
import pytest

import orientrack
from conftest import SOURCE_DIR, course_file, run_tool

LOADERS = {
    "kImu": orientrack.load_imu,
    "kGroundTruth": orientrack.load_truth,
    "kTrajectory": orientrack.load_trajectory,
    "kCamera": orientrack.load_camera,
    "kPickle": orientrack.load_pickle,
}


def bad_input_cases():
    """The cases of tests/bad_inputs_test.cc (file, loader, words of the message), read from its
    kCases table so that both suites check the same list."""
    text = (SOURCE_DIR / "tests" / "bad_inputs_test.cc").read_text()
    table = text[text.index("const Case kCases[] = {"):]
    table = table[: table.index("\n};")]
    cases = re.findall(r'\{"((?:bad_inputs|generated)/[^"]+)",\s*Loader::(k\w+),\s*"((?:[^"\\]|\\.)*)"\}', table)
    assert len(cases) > 60, "the kCases table of tests/bad_inputs_test.cc changed its form"
    return cases


def corpus_path(bad_inputs_dir, file):
    folder, name = file.split("/", 1)
    return bad_inputs_dir[folder] / name


@pytest.mark.parametrize("file, loader, problem", bad_input_cases())
def test_bad_input_raises_naming_the_file_and_the_problem(bad_inputs_dir, file, loader, problem):
    path = corpus_path(bad_inputs_dir, file)
    with pytest.raises((ValueError, OSError)) as raised:
        LOADERS[loader](path)
    message = str(raised.value)
    assert str(path) in message and problem.replace('\\"', '"') in message and "\n" not in message


def test_every_loader_on_every_file_fails_cleanly(bad_inputs_dir):
    files = [p for folder in bad_inputs_dir.values() for p in sorted(folder.rglob("*"))
             if p.is_file() and p.suffix != ".md"]
    assert len(files) > 60
    failures = 0
    for path in files:
        for loader in LOADERS.values():
            try:
                loader(path)
            except (ValueError, OSError) as e:
                failures += 1
                assert str(path) in str(e) and "\n" not in str(e), (loader.__name__, str(path), str(e))
    assert failures > len(files) * 3  # most files are bad for most loaders


def test_malicious_pickles_are_refused_by_every_reader(bad_inputs_dir, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a payload that ran would leave its traces here
    malicious = [p for folder in bad_inputs_dir.values() for p in sorted(folder.glob("*.p"))
                 if re.match(r"(global_|inst_|p2_|p4_)", p.name)]
    assert len(malicious) >= 8
    for path in malicious:
        for loader in LOADERS.values():
            with pytest.raises(ValueError, match=r"(GLOBAL|STACK_GLOBAL|INST) '[\w.]+ \w+' is not allowed"):
                loader(path)
        with pytest.raises(ValueError, match="is not allowed"):
            orientrack.loads_pickle(path.read_bytes(), name=path.name)
    assert list(tmp_path.iterdir()) == []


def test_arbitrary_bytes_in_a_refused_global_still_give_one_line():
    with pytest.raises(ValueError, match=r"byte 0: GLOBAL '\\xffos system' is not allowed"):
        orientrack.loads_pickle(b"c\xffos\nsystem\n(S'x'\ntR.")


def test_every_prefix_of_a_pickle_is_refused(imu1_path):
    data = imu1_path.read_bytes()
    for n in list(range(0, 400)) + list(range(400, len(data), 4999)) + [len(data) - 1]:
        with pytest.raises(ValueError, match="prefix.p"):
            orientrack.loads_pickle(data[:n], name="prefix.p")
    assert set(orientrack.loads_pickle(data)) == {"ts", "vals"}


def test_unreadable_paths_raise_oserrors(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"missing\.p: cannot open"):
        orientrack.load_imu(tmp_path / "missing.p")
    with pytest.raises(IsADirectoryError, match=str(tmp_path)):
        orientrack.load_truth(tmp_path)
    with pytest.raises(FileNotFoundError):
        orientrack.load_camera(tmp_path / "missing_folder")
    with pytest.raises(TypeError, match="expected a path"):
        orientrack.load_imu(3)


def test_file_errors_are_the_tools_messages(tmp_path, bad_inputs_dir):
    # The same line solve_trajectory prints after "solve_trajectory: error: ".
    import subprocess
    from conftest import BIN_DIR

    path = bad_inputs_dir["bad_inputs"] / "global_os_system.p"
    done = subprocess.run([str(BIN_DIR / "solve_trajectory"), f"--imu={path}", f"--out={tmp_path}/t.csv"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 1
    with pytest.raises(ValueError) as raised:
        orientrack.load_imu(path)
    assert done.stderr.strip() == f"solve_trajectory: error: {raised.value}"


@pytest.mark.parametrize(
    "keywords, exception, message",
    [
        ({"node_spacing_s": -1}, ValueError, "node_spacing_s=-1: must be >= 0"),
        ({"gyro_noise_rad_s_sqrt_hz": 0}, ValueError, "gyro_noise_rad_s_sqrt_hz=0: must be > 0"),
        ({"node_spacing_s": float("nan")}, ValueError, "node_spacing_s=nan: must be finite"),
        ({"max_num_iterations": 0}, ValueError, r"max_num_iterations=0: must be in \[1, 100000\]"),
        ({"max_num_iterations": 2.5}, ValueError, "max_num_iterations=2.5: must be an integer"),
        ({"max_num_iterations": 2**40}, ValueError, "max_num_iterations=1099511627776: is out of range"),
        ({"estimate_gyro_bias": 1}, ValueError, "estimate_gyro_bias=1: must be true or false"),
        ({"node_spacing_s": "0.1"}, ValueError, "node_spacing_s='0.1': must be a number"),
        ({"node_spacing_s": None}, ValueError, "node_spacing_s=None: must be a number"),
        ({"node_spacing_s": True}, ValueError, "node_spacing_s=true: must be a number"),
        ({"backend": "nope"}, ValueError, "backend=nope: must be ceres_lm, ceres_dogleg, pgd or gyro"),
        ({"cost_model": "nope"}, ValueError, r"cost_model=nope: must be weighted or report \(alias seed\)"),
        ({"accel_model": 3}, ValueError, "accel_model=3: must be velocity or direction"),
        ({"nodes": 3}, ValueError, "nodes: unknown keyword"),
        ({"node_spacing": 0.1}, ValueError, "did you mean 'node_spacing_s'"),
        ({"cancelled": True}, ValueError, "cancelled: unknown keyword"),
        ({"hfov_deg": 50}, ValueError, "hfov_deg: needs camera="),
    ],
)
def test_bad_options_raise_naming_the_keyword(recording1, keywords, exception, message):
    with pytest.raises(exception, match=message):
        orientrack.solve(recording1, **keywords)


def test_option_messages_are_the_flags(tmp_path, imu1_path, recording1):
    # solve_trajectory --node_spacing_s=-1 prints the same words as a flag.
    import subprocess
    from conftest import BIN_DIR

    done = subprocess.run([str(BIN_DIR / "solve_trajectory"), f"--imu={imu1_path}", f"--out={tmp_path}/t.csv",
                           "--node_spacing_s=-1"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    with pytest.raises(ValueError) as raised:
        orientrack.solve(recording1, node_spacing_s=-1)
    assert done.stderr.strip() == f"solve_trajectory: error: --{raised.value}"


def test_camera_keyword_errors(recording1):
    camera = orientrack.Camera.from_arrays(np.zeros((2, 240, 320, 3), np.uint8), recording1.t[[100, 200]])
    for keywords, message in [
        ({"camera_rotation_sigma_deg": 0}, "camera_rotation_sigma_deg=0: must be > 0"),
        ({"camera_rotation_deg": (200, 0, 0)}, "camera_rotation_deg=200,0,0: the rotation must be below 180 deg"),
        ({"camera_rotation_deg": (1, 2)}, "camera_rotation_deg=.*: must be three numbers"),
        ({"camera_model": "fisheye"}, "camera_model=fisheye: must be equiangular or pinhole"),
        ({"hfov_deg": 200}, r"hfov_deg=200: must be in \(0, 180\)"),
        ({"feature_sigma_px": -1}, "feature_sigma_px=-1: must be > 0"),
        ({"vision_start_from_pairs": "yes"}, "vision_start_from_pairs='yes': must be True or False"),
        ({"time_offset_s": float("nan")}, "time_offset_s=nan: must be finite, within 10 s"),
    ]:
        with pytest.raises(ValueError, match=message):
            orientrack.solve(recording1, camera=camera, **keywords)


def test_the_interpreter_survives_a_failed_call():
    # After all of the above in one process: the module still works.
    rec = orientrack.Recording.from_arrays(np.arange(300) * 0.01, np.zeros((300, 3)), np.tile([0, 0, 9.80665], (300, 1)))
    assert orientrack.solve(rec).summary["samples"] == 300
    assert os.getpid() > 0


def test_flags_of_the_helpers_are_booleans_not_truthy(tmp_path, recording1):
    # A string is no flag: "no" used to read as True (and save_camera wrote a folder).
    with pytest.raises(ValueError, match="rest_found='no': must be True or False"):
        orientrack.estimator_options(rest_found="no")
    solution = orientrack.solve(recording1)
    with pytest.raises(ValueError, match="series='no': must be True or False"):
        orientrack.evaluate(solution, course_file("viconRot1.p"), series="no")
    camera = orientrack.Camera.from_arrays(np.zeros((2, 240, 320, 3), np.uint8), [1.0, 2.0])
    with pytest.raises(ValueError, match="folder='no': must be True or False"):
        orientrack.save_camera(tmp_path / "c.p", camera, folder="no")
    assert not (tmp_path / "c.p").exists()


def test_an_unknown_sensor_is_named():
    # load_imu refused it, the option helpers took the generic defaults.
    with pytest.raises(ValueError, match="sensor='foo': unknown sensor"):
        orientrack.OnlineEstimator(sensor="foo")
    with pytest.raises(ValueError, match="sensor='foo': unknown sensor"):
        orientrack.estimator_options(sensor="foo")
    assert orientrack.estimator_options(sensor="") == orientrack.estimator_options()
