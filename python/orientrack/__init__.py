"""orientrack: IMU orientation estimation, safe readers of the course's files and a panorama stitcher.

A binding over orientrack's C++ libraries (not a re-implementation): the same solver, readers and
stitcher as the command-line tools, with numpy arrays in and out (float64 unless said otherwise).

Conventions: time in seconds; angular rate in rad/s; specific force in m/s^2; orientations are
unit quaternions world <- body, Hamilton, w first, as (N, 4) arrays ``q_wxyz``; body frame x forward,
y left, z up. Images are uint8 RGB (rows, cols, 3) or RGBA (rows, cols, 4).

Reading files::

    rec = orientrack.load_imu("imuRaw1.p")          # Recording: .t (N,), .gyro_rad_s (N, 3), ...
    truth = orientrack.load_truth("viconRot1.p")    # Truth: .t, .q_wxyz, .valid
    arrays = orientrack.load_pickle("any.p")        # dict of numpy arrays; never runs the file's code

Solving and scoring::

    sol = orientrack.solve(rec)                     # Solution: .t, .q_wxyz, .summary
    scores = orientrack.evaluate(sol, truth)        # the keys evaluate_trajectory prints

Errors: a bad file raises ValueError (or FileNotFoundError / IsADirectoryError / PermissionError
when it cannot be read) with the one-line message the tools print after "tool: error: "; a bad
option raises ValueError in the keyword's words, e.g. "node_spacing_s=-1: must be >= 0"; Ctrl-C
during a solve, stitch or render raises KeyboardInterrupt. Solves, stitches and renders run with
the GIL released.
"""

import difflib
import numbers
import os
import warnings

import numpy as np

from . import _orientrack as _ext

__version__ = "0.1.0"

__all__ = [
    "Camera",
    "OnlineEstimator",
    "Recording",
    "Solution",
    "Trajectory",
    "Truth",
    "covered_psnr",
    "estimator_options",
    "evaluate",
    "load_camera",
    "load_imu",
    "load_pickle",
    "load_trajectory",
    "load_truth",
    "load_world_image",
    "loads_pickle",
    "render_camera_frames",
    "save_camera",
    "save_trajectory",
    "simulate_imu",
    "solve",
    "stitch",
]

Recording = _ext.Recording
Truth = _ext.Truth
Trajectory = _ext.Trajectory
Camera = _ext.Camera

# ------------------------------------------------------------------------------------------------
# Keyword checks: each keyword's value is converted to the type the C++ side takes, or ValueError
# names the keyword.


def _path(path, what="path"):
    try:
        return os.fspath(path)
    except TypeError:
        raise TypeError(f"{what}: expected a path (str or os.PathLike), got {type(path).__name__}") from None


def _int(name, value, low=-(2**31), high=2**31 - 1):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name}={value!r}: must be an integer")
    value = int(value)
    if not low <= value <= high:
        raise ValueError(f"{name}={value}: must be in [{low}, {high}]")
    return value


def _float(name, value):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name}={value!r}: must be a number")
    return float(value)


def _bool(name, value):
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name}={value!r}: must be True or False")
    return bool(value)


def _str(name, value):
    if not isinstance(value, str):
        raise ValueError(f"{name}={value!r}: must be a string")
    return value


# The sensor presets (estimator/estimator_options.h, EstimatorOptions::ForSensor).
_SENSORS = ("ece276a", "si", "broad")


def _sensor(value, generic=False):
    """A sensor preset's name ("" too where the generic defaults are meant)."""
    _str("sensor", value)
    if value not in _SENSORS and not (generic and value == ""):
        names = ", ".join(("''",) * generic + _SENSORS)
        raise ValueError(f"sensor={value!r}: unknown sensor (expected {names})")
    return value


def _frame_indices(name, value, num_frames):
    try:
        indices = list(value)
    except TypeError:
        raise ValueError(f"{name}={value!r}: must be a sequence of frame indices") from None
    return [_int(f"{name}[{i}]", v, 0, num_frames - 1) for i, v in enumerate(indices)]


def _vector3(name, value):
    try:
        values = [float(v) for v in value]
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r}: must be three numbers rx, ry, rz [deg]") from None
    if len(values) != 3:
        raise ValueError(f"{name}={value!r}: must be three numbers rx, ry, rz [deg]")
    return values


def _float_array(value, what):
    try:
        return np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{what}: expected an array of numbers ({e})") from None


# ------------------------------------------------------------------------------------------------
# The recording types (C++ classes; the constructors below are the public ones).


def _recording_from_arrays(t, gyro_rad_s, accel_m_s2, source="arrays"):
    """A recording from a user's own data, calibrated as an IMU CSV file is.

    t: (N,) timestamps [s], increasing (repeated timestamps are dropped and counted).
    gyro_rad_s: (N, 3) angular rate, body frame [rad/s].
    accel_m_s2: (N, 3) specific force, body frame [m/s^2] (+9.81 on z when level at rest).
    source: names the data in messages and in Solution.summary["imu"]. Default "arrays".

    As load_imu does for a CSV (sensor "si"): the rest is detected and the mean gyro over it
    removed; units that look wrong (time in ms, gyro in deg/s, accel in g) are refused.
    Raises ValueError on bad shapes, non-finite values, time going backwards, too few samples.
    """
    return Recording._from_arrays(
        _float_array(t, f"{source}: t"),
        _float_array(gyro_rad_s, f"{source}: gyro_rad_s"),
        _float_array(accel_m_s2, f"{source}: accel_m_s2"),
        _str("source", source),
    )


def _recording_repr(self):
    return (
        f"<orientrack.Recording {self.source!r}: {len(self)} samples, sensor {self.sensor}, "
        f"rest {self.static_period_s:.2f} s>"
    )


Recording.from_arrays = staticmethod(_recording_from_arrays)
Recording.__repr__ = _recording_repr
Recording.__doc__ = """A calibrated IMU recording (load_imu, Recording.from_arrays).

Arrays (copies): t (N,) [s]; gyro_rad_s (N, 3) [rad/s], the zero-rate level removed;
accel_m_s2 (N, 3) [m/s^2] (accel_g in g). Calibration: sensor, rest_found, static_period_s,
static_period_start_s, gyro_zero_rate_level_rad_s (3,), gravity_imu_g (3,), samples_in,
duplicates_dropped, gaps, max_gap_s, median_dt_s; source (the file)."""


def _trajectory_from_arrays(t, q_wxyz, source="arrays"):
    """A trajectory from arrays: t (N,) [s] strictly increasing, q_wxyz (N, 4) world <- body, w first.

    Quaternions are normalised; a zero or non-finite one, or time not increasing, is a ValueError.
    """
    return Trajectory._from_arrays(
        _float_array(t, f"{source}: t"), _float_array(q_wxyz, f"{source}: q_wxyz"), _str("source", source)
    )


Trajectory.from_arrays = staticmethod(_trajectory_from_arrays)
Trajectory.__repr__ = lambda self: f"<orientrack.Trajectory {self.source!r}: {len(self)} samples>"
Trajectory.__doc__ = """An orientation trajectory: t (N,) [s], q_wxyz (N, 4) world <- body, w first.

From solve() (Solution.trajectory), load_trajectory(), Trajectory.from_arrays()."""

Truth.__repr__ = lambda self: (
    f"<orientrack.Truth {self.source!r}: {len(self)} samples, {int(self.valid.sum())} valid>"
)
Truth.__doc__ = """Orientation ground truth (load_truth): every sample of the file.

t (N,) [s]; q_wxyz (N, 4) world <- body, w first (identity where not valid); valid (N,) bool
(False for NaN, zero or non-rotation samples); scored (N,) bool (BROAD's movement mask, else valid)."""


def _camera_from_arrays(frames, t, source="arrays"):
    """Camera frames from arrays: frames (K, rows, cols, 3) uint8 RGB, t (K,) timestamps [s].

    The frames are copied into the course's layout (rows, cols, 3, K).
    """
    frames = np.asarray(frames)
    if frames.dtype != np.uint8:
        raise ValueError(f"{source}: frames: expected uint8 (K, rows, cols, 3), got {frames.dtype}")
    if frames.ndim != 4:
        raise ValueError(f"{source}: frames: expected uint8 (K, rows, cols, 3), got shape {frames.shape}")
    frames_hwck = np.ascontiguousarray(np.moveaxis(frames, 0, -1))
    return Camera._from_hwck(frames_hwck, _float_array(t, f"{source}: t"), _str("source", source))


Camera.from_arrays = staticmethod(_camera_from_arrays)
Camera.__repr__ = lambda self: (
    f"<orientrack.Camera {self.source!r}: {len(self)} frames of {self.rows} x {self.cols}>"
)
Camera.__doc__ = """Camera frames (load_camera, render_camera_frames, Camera.from_arrays).

frames (K, rows, cols, 3) uint8 RGB, a read-only view (no copy) into the recording, which keeps
the course's layout (rows, cols, 3, K); t (K,) frame timestamps [s]; rows, cols; source."""


class Solution:
    """What solve() returns.

    trajectory: Trajectory, one orientation per IMU sample (t, q_wxyz are its arrays).
    summary: dict with the keys of solve_trajectory's summary.json (iterations, costs, biases, ...;
        with a camera also the vision keys: cam, vision_used, camera_body_rotation_deg, ...).
    options: dict of every EstimatorOptions field as the solve used it (sensor defaults included).
    With a camera: camera_trajectory (Trajectory, one row per frame used, t = the frame's timestamp,
    q = world <- camera), q_body_camera_wxyz (4,) (R_body_camera), camera_time_offset_s (camera
    clock minus IMU clock [s]); else these are None.
    With uncertainty=True: tilt_sigma_deg, heading_sigma_deg (N,) 1-sigma per sample (heading relative
    to the first sample's); else None.
    library_call_s: wall time of the library call (EstimateTrajectory or SolveVisualInertial) [s];
    summary["solve_time_s"] is the part the library times itself.
    """

    def __init__(self, raw):
        self.trajectory = raw["trajectory"]
        self.summary = raw["summary"]
        self.options = dict(raw["options"])
        self.camera_trajectory = raw.get("camera_trajectory")
        self.q_body_camera_wxyz = raw.get("q_body_camera_wxyz")
        self.camera_time_offset_s = raw.get("camera_time_offset_s")
        self.library_call_s = raw["library_call_s"]
        self.tilt_sigma_deg = raw.get("tilt_sigma_deg")
        self.heading_sigma_deg = raw.get("heading_sigma_deg")

    @property
    def t(self):
        """Timestamps (N,) [s], those of the recording."""
        return self.trajectory.t

    @property
    def q_wxyz(self):
        """Orientations (N, 4), world <- body, w first."""
        return self.trajectory.q_wxyz

    @property
    def frames_dropped(self):
        """Indices of the frames the vision solve dropped (summary["frames_dropped"]'s frames:
        no verified pair, contradicting the gyro, outside the IMU recording), sorted; [] without a
        camera. stitch(..., exclude_frames=solution.frames_dropped) leaves them out."""
        return sorted({d["frame"] for d in self.summary.get("frames_dropped", [])})

    def __len__(self):
        return len(self.trajectory)

    def __repr__(self):
        s = self.summary
        return (
            f"<orientrack.Solution of {s['imu']!r}: {s['samples']} samples, {s['backend']}, "
            f"{s['iterations']} iterations, converged {s['converged']}>"
        )


def _as_trajectory(value, what):
    """A Trajectory from a Trajectory, a Solution, a Truth (its valid samples), a (t, q_wxyz) pair
    or a path (load_trajectory)."""
    if isinstance(value, Trajectory):
        return value
    if isinstance(value, Solution):
        return value.trajectory
    if isinstance(value, Truth):
        return Trajectory._from_truth(value)
    if isinstance(value, (str, os.PathLike)):
        return load_trajectory(value)
    if isinstance(value, (tuple, list)) and len(value) == 2:
        return _trajectory_from_arrays(value[0], value[1], source=what)
    raise TypeError(
        f"{what}: expected a Solution, Trajectory, Truth, (t, q_wxyz) pair or path, got {type(value).__name__}"
    )


# ------------------------------------------------------------------------------------------------
# Readers and writers.


def load_imu(path, sensor="auto"):
    """An IMU recording from a file, calibrated: what solve_trajectory --imu reads.

    path: imuRawN.p / .mat (raw counts), a BROAD trial .mat, or a CSV with header
        t,gx,gy,gz,ax,ay,az (s, rad/s, m/s^2). The format is detected from the content.
    sensor: "auto" (default; ece276a for raw counts, si otherwise, broad for a BROAD trial),
        "ece276a", "si" or "broad" (the tools' --sensor).
    Returns a Recording. Pickles are read by orientrack's own unpickler, which only builds numpy
    arrays: a file's code is never run. Raises ValueError / OSError naming the file.
    """
    return _ext.load_imu(_path(path), _str("sensor", sensor))


def load_truth(path):
    """Ground truth: viconRotN.p / .mat, a BROAD trial .mat, or a trajectory CSV t,qw,qx,qy,qz.

    Returns a Truth (every sample, with its valid flags). Raises ValueError / OSError naming the file.
    """
    return _ext.load_truth(_path(path))


def load_trajectory(path):
    """A trajectory: a CSV t,qw,qx,qy,qz (solve_trajectory's output) or a ground-truth file's
    valid samples. Returns a Trajectory."""
    return _ext.load_trajectory(_path(path))


def load_camera(path, timestamps=None):
    """Camera frames: a camN.p pickle ({'cam': uint8 (rows, cols, 3, K), 'ts': (1, K)}), a folder
    of images with timestamps.csv (or the ASL layout's cam0/), or a video file (anything OpenCV's
    video I/O reads) with `timestamps`, a CSV with header frame,t listing frame 0, 1, ... in
    order (for a folder, `timestamps` replaces its timestamps.csv). A video is decoded whole
    here: a Camera's frames are one numpy array (the command-line tools decode a batch at a
    time). Returns a Camera."""
    return _ext.load_camera(_path(path), "" if timestamps is None else _path(timestamps, "timestamps"))


def load_pickle(path):
    """The arrays of a pickle file as a dict of numpy arrays, without running any of its code.

    Takes protocols 0-5 and what numpy writes (ndarrays of u1 u2 i2 i4 i8 f4 f8, Python 2 and 3
    layouts, numpy 1 and 2 module names); Python int/float/bool values become 0-d float64 arrays,
    other values are skipped. A bare array comes back under the key "". Anything else (a global
    other than numpy's array builders, e.g. os.system) raises ValueError naming it and its byte
    offset, where pickle.load would have run it.
    """
    return _ext.load_pickle(_path(path))


def loads_pickle(data, name="<bytes>"):
    """load_pickle for bytes in memory; `name` starts error messages."""
    return _ext.loads_pickle(bytes(data), _str("name", name))


def load_world_image(path):
    """An equirectangular (2:1) photograph as (rows, cols, 3) uint8 RGB, for render_camera_frames."""
    return _ext.load_world_image(_path(path))


def save_trajectory(path, trajectory, format="quaternion"):
    """Writes a trajectory CSV (atomically) as solve_trajectory --out does.

    trajectory: a Solution, Trajectory, Truth or (t, q_wxyz).
    format: "quaternion" (t,qw,qx,qy,qz, what every reader takes; default), "euler_zyx_deg" or
        "rotation_matrix" (solve_trajectory --format).
    """
    _ext.save_trajectory(_path(path), _as_trajectory(trajectory, "trajectory"), _str("format", format))


def save_camera(path, camera, folder=None):
    """Writes camera frames as render_camera_frames --out does: a protocol 4 camN.p pickle (Python's
    pickle.load reads it), for a path ending in "/" or an existing folder (or folder=True),
    frame_000000.png ... and timestamps.csv, or for a video name (clip.avi: Motion JPEG, clip.mp4:
    MPEG-4; lossy) the video and its timestamps as clip.csv (frame,t). Each file is written
    atomically."""
    path = _path(path)
    if folder is None:
        folder = path.endswith("/") or os.path.isdir(path)
    folder = _bool("folder", folder)
    if not isinstance(camera, Camera):
        raise TypeError(f"camera: expected a Camera, got {type(camera).__name__}")
    _ext.save_camera(path, camera, folder)


# ------------------------------------------------------------------------------------------------
# Solve and evaluate.

_CAMERA_KEYWORDS = {
    # keyword: default (solve_trajectory's and the stitcher's flag defaults)
    "camera_model": "equiangular",
    "hfov_deg": 60.0,
    "vfov_deg": 45.0,
    "focal_length_px": 0.0,
    "camera_rotation_deg": (0.0, 0.0, 0.0),
    "camera_rotation_sigma_deg": 5.0,
    "camera_calibration": "",
    "time_offset_s": 0.0,
    "time_offset_sigma_s": 0.1,
    "feature_sigma_px": 0.7,
    "vision_start_from_pairs": True,
    "vision_check_consistency": True,
    "vision_photometric_pairs": True,
    "cam_exposure_s": 0.0,
}


def estimator_options(sensor="", rest_found=True):
    """Every EstimatorOptions field solve() takes as a keyword, with its default for `sensor`
    ("" = generic; "ece276a" has its own gyro priors) and a log with or without a rest."""
    return dict(_ext.estimator_option_defaults(_sensor(sensor, generic=True),
                                               _bool("rest_found", rest_found)))


_OPTION_TYPES = dict(_ext.estimator_option_fields())


def _option_value(name, value):
    kind = _OPTION_TYPES[name]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral):
        value = int(value)
        if not -(2**63) <= value < 2**63:
            raise ValueError(f"{name}={value}: out of range")
        return value
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, str):
        return value
    expected = {"bool": "True or False", "int": "an integer", "float": "a number", "str": "a string"}[kind]
    raise ValueError(f"{name}={value!r}: must be {expected}")


def solve(recording, backend="ceres_lm", camera=None, uncertainty=False, **options):
    """Estimates the orientation at every IMU sample: solve_trajectory's solve, the same result.

    recording: a Recording (load_imu, Recording.from_arrays) or a path (load_imu(path)).
    backend: "ceres_lm" (default), "ceres_dogleg", "pgd" (the course's projected gradient descent;
        cost_model "report" unless given) or "gyro" (integration only).
    camera: optional Camera (load_camera, render_camera_frames): its frames join the solve as
        rotation-only bearing residuals; the camera's mounting and clock offset are estimated with
        it (solve_trajectory --cam). Then also, as solve_trajectory's flags of the same names:
        camera_model ("equiangular" or "pinhole"), hfov_deg (60), vfov_deg (45), focal_length_px
        (0: from hfov_deg), camera_rotation_deg (prior of R_body_camera, rotation vector,
        (0, 0, 0)), camera_rotation_sigma_deg (5), time_offset_sigma_s (0.1), feature_sigma_px
        (0.7), vision_start_from_pairs (True: the joint solve starts from the pairs' time offset
        and rotation averaging; False: from the IMU-only trajectory), vision_check_consistency
        (True: frames whose content contradicts the gyro are dropped, with the reason in the
        summary's frames_dropped, and left out of camera_trajectory), vision_photometric_pairs
        (True: frames without a verified feature pair are aligned to their neighbours from their
        pixels), cam_exposure_s (the frames' exposure time [s]: their motion blur modelled in
        those alignments from the gyro; 0: not modelled), camera_calibration (an
        ASL sensor.yaml or Kalibr camchain.yaml; "" (default): the one in the camera's folder,
        if any; "none": no file; its intrinsics define the camera unless a camera model keyword
        is given, its extrinsic and time shift are the priors unless camera_rotation_deg /
        time_offset_s is), time_offset_s (prior mean of the camera clock offset, 0). The
        frames' size is the camera's.
    uncertainty: also the solve's marginal covariances (solve_trajectory --uncertainty): the
        Solution's tilt_sigma_deg and heading_sigma_deg, the summary's final_heading_sigma_deg.
    **options: any EstimatorOptions field by name (estimator_options() lists them with their
        defaults), e.g. node_spacing_s=0.2, gyro_noise_rad_s_sqrt_hz=0.01, max_num_iterations=50.
        Defaults are the sensor's (EstimatorOptions::ForSensor), as for the tool.

    Returns a Solution. Raises ValueError for an unknown keyword or an invalid value (naming it),
    RuntimeError when the solver fails, KeyboardInterrupt on Ctrl-C. Warns (RuntimeWarning) when
    the solve did not converge, as the tool does. The GIL is released while it runs.
    """
    if isinstance(recording, (str, os.PathLike)):
        recording = load_imu(recording)
    if not isinstance(recording, Recording):
        raise TypeError(f"recording: expected a Recording or a path, got {type(recording).__name__}")
    camera_keywords = {k: options.pop(k) for k in list(options) if k in _CAMERA_KEYWORDS}
    if camera is None and camera_keywords:
        raise ValueError(f"{sorted(camera_keywords)[0]}: needs camera= (a vision-aided solve)")
    if camera is not None and not isinstance(camera, Camera):
        if isinstance(camera, (str, os.PathLike)):
            camera = load_camera(camera)
        else:
            raise TypeError(f"camera: expected a Camera or a path, got {type(camera).__name__}")
    values = [("backend", _str("backend", backend))]
    for name, value in options.items():
        if name not in _OPTION_TYPES:
            close = difflib.get_close_matches(name, list(_OPTION_TYPES) + list(_CAMERA_KEYWORDS), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(f"{name}: unknown keyword (not an EstimatorOptions field{hint})")
        values.append((name, _option_value(name, value)))
    cam = dict(_CAMERA_KEYWORDS, **camera_keywords)
    raw = _ext.solve(
        recording,
        values,
        camera,
        _str("camera_model", cam["camera_model"]),
        _float("hfov_deg", cam["hfov_deg"]),
        _float("vfov_deg", cam["vfov_deg"]),
        _float("focal_length_px", cam["focal_length_px"]),
        _vector3("camera_rotation_deg", cam["camera_rotation_deg"]),
        _float("camera_rotation_sigma_deg", cam["camera_rotation_sigma_deg"]),
        _float("time_offset_sigma_s", cam["time_offset_sigma_s"]),
        _float("feature_sigma_px", cam["feature_sigma_px"]),
        _bool("vision_start_from_pairs", cam["vision_start_from_pairs"]),
        _bool("vision_check_consistency", cam["vision_check_consistency"]),
        _bool("vision_photometric_pairs", cam["vision_photometric_pairs"]),
        _float("cam_exposure_s", cam["cam_exposure_s"]),
        _bool("uncertainty", uncertainty),
        _str("camera_calibration", os.fspath(cam["camera_calibration"])),
        any(k in camera_keywords for k in ("camera_model", "hfov_deg", "vfov_deg", "focal_length_px")),
        "camera_rotation_deg" in camera_keywords,
        _float("time_offset_s", cam["time_offset_s"]),
        "time_offset_s" in camera_keywords,
    )
    if raw["warning"]:
        warnings.warn(f"{recording.source}: {raw['warning']}", RuntimeWarning, stacklevel=2)
    if camera is not None and raw.get("vision_skipped_reason"):
        warnings.warn(
            f"{camera.source}: vision not used: {raw['vision_skipped_reason']}; the result is the IMU's alone",
            RuntimeWarning,
            stacklevel=2,
        )
    return Solution(raw)



class OnlineEstimator:
    """The online estimator (solve_trajectory --online): the batch's model over a sliding window,
    fed as samples arrive; each sample's orientation is final once it is lag_s old (0: causal).

    sensor: "si" (default), "broad" or "ece276a": the estimator defaults of that sensor type (the
        samples themselves are SI: gyro rad/s, accelerometer m/s^2, body frame).
    lag_s: >= 0 [s]. window_s: span of the nodes solved together [s] (at least lag_s plus one
        node spacing is kept); 0: the sensor's default (ece276a 2 s, others 0.6 s).
        rest_found: whether the zero-rate level was measured on a rest
        (False, the default for a stream: the bias gets the wide no-rest prior).
    **options: EstimatorOptions fields by name, as for solve().

    add(t, gyro_rad_s, accel_m_s2): one sample (t a number, the vectors (3,)) or arrays (N,),
        (N, 3); returns a Trajectory of the rows that became final (possibly empty). Repeated
        timestamps are dropped (stats["duplicates_dropped"]); time going backwards or a
        non-finite value raises ValueError naming the sample, and the estimator takes no more.
        The GIL is released while the samples are processed.
    finish(): end of input: a Trajectory of every row not yet returned.
    current(): (t, q_wxyz (1, 4)) at the newest sample, or None before the first.
    stats: samples, duplicates_dropped, nodes, updates, rests, gyro_dropouts, rows,
        solve_time_s, update_p50_ms, update_p99_ms.
    """

    def __init__(self, sensor="si", lag_s=0.0, window_s=0.0, rest_found=False, **options):
        values = []
        for name, value in options.items():
            if name not in _OPTION_TYPES:
                close = difflib.get_close_matches(name, list(_OPTION_TYPES), n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise ValueError(f"{name}: unknown keyword (not an EstimatorOptions field{hint})")
            values.append((name, _option_value(name, value)))
        self._impl = _ext.OnlineEstimator(
            _sensor(sensor), _bool("rest_found", rest_found), values,
            _float("lag_s", lag_s), _float("window_s", window_s))

    def add(self, t, gyro_rad_s, accel_m_s2):
        t = np.atleast_1d(_float_array(t, "t"))
        gyro = _float_array(gyro_rad_s, "gyro_rad_s")
        accel = _float_array(accel_m_s2, "accel_m_s2")
        if gyro.ndim == 1:
            gyro = gyro.reshape(1, -1)
        if accel.ndim == 1:
            accel = accel.reshape(1, -1)
        return self._impl.add(t, gyro, accel)

    def finish(self):
        return self._impl.finish()

    def current(self):
        return self._impl.current()

    @property
    def stats(self):
        return self._impl.stats

    def __repr__(self):
        return f"<orientrack.OnlineEstimator: {self.stats['samples']} samples>"

def evaluate(estimate, truth, series=False):
    """Scores an estimate against ground truth: evaluate_trajectory's figures.

    estimate: a Solution, Trajectory, (t, q_wxyz) pair or trajectory file.
    truth: a Truth (load_truth) or a path to one, or a trajectory (every sample scored).
    Returns a dict with evaluate_trajectory's keys: raw_total_deg, total_deg, inclination_deg,
    heading_deg, heading_offset_deg, aligned_total_deg (RMSE [deg]), samples, truth_invalid.
    series=True: returns (scores, arrays) with the per-sample errors its plots draw: t,
    total_error_deg, inclination_error_deg, heading_error_deg (N,) and estimate_rpy_deg,
    truth_rpy_deg (N, 3) (roll, pitch, yaw ZYX) at the scored truth samples.
    Raises ValueError when no truth sample can be scored.
    """
    estimate = _as_trajectory(estimate, "estimate")
    if isinstance(truth, (str, os.PathLike)):
        truth = load_truth(truth)
    elif not isinstance(truth, Truth):
        truth = Truth._from_trajectory(_as_trajectory(truth, "truth"))
    series = _bool("series", series)
    scores, arrays = _ext.evaluate(estimate, truth, series)
    return (scores, arrays) if series else scores


def simulate_imu(
    trajectory,
    rate_hz=100.0,
    *,
    latency_s=0.0,
    gyro_noise_rad_s_sqrt_hz=0.0,
    accel_noise_m_s2_sqrt_hz=0.0,
    gyro_bias_rad_s=(0.0, 0.0, 0.0),
    accel_bias_m_s2=(0.0, 0.0, 0.0),
    gyro_bias_walk_rad_s2_sqrt_hz=0.0,
    accel_bias_walk_m_s3_sqrt_hz=0.0,
    gyro_scale_error=(0.0, 0.0, 0.0),
    accel_scale_error=(0.0, 0.0, 0.0),
    seed=1,
):
    """A simulated 6-axis IMU on an orientation trajectory: simulate_imu's samples, as a Recording
    (calibrated as Recording.from_arrays does). The sensor frame is exactly the trajectory's body
    frame and its clock the trajectory's plus latency_s; the defaults are a perfect IMU. Keywords
    as the tool's flags (core/imu_simulator.h). Raises ValueError naming a bad keyword."""
    t, gyro, accel = _ext.simulate_imu(
        _as_trajectory(trajectory, "trajectory"),
        _float("rate_hz", rate_hz),
        _float("latency_s", latency_s),
        _float("gyro_noise_rad_s_sqrt_hz", gyro_noise_rad_s_sqrt_hz),
        _float("accel_noise_m_s2_sqrt_hz", accel_noise_m_s2_sqrt_hz),
        _vector3("gyro_bias_rad_s", gyro_bias_rad_s),
        _vector3("accel_bias_m_s2", accel_bias_m_s2),
        _float("gyro_bias_walk_rad_s2_sqrt_hz", gyro_bias_walk_rad_s2_sqrt_hz),
        _float("accel_bias_walk_m_s3_sqrt_hz", accel_bias_walk_m_s3_sqrt_hz),
        _vector3("gyro_scale_error", gyro_scale_error),
        _vector3("accel_scale_error", accel_scale_error),
        _int("seed", seed, 0, 2**63 - 1),
    )
    return Recording.from_arrays(t, gyro, accel, source="simulated")


# ------------------------------------------------------------------------------------------------
# Panoramas and the camera simulator.


def _camera_model_keywords(camera_model, hfov_deg, vfov_deg, focal_length_px):
    return (
        _str("camera_model", camera_model),
        _float("hfov_deg", hfov_deg),
        _float("vfov_deg", vfov_deg),
        _float("focal_length_px", focal_length_px),
    )


def stitch(
    camera,
    trajectory,
    width_px=1920,
    projection="equirectangular",
    blend="feather",
    *,
    cylindrical_max_elevation_deg=60.0,
    multiband_num_bands=5,
    num_threads=0,
    camera_model=None,
    hfov_deg=None,
    vfov_deg=None,
    focal_length_px=None,
    camera_calibration="",
    exclude_frames=(),
    return_report=False,
):
    """Stitches camera frames along an orientation trajectory into a panorama: stitch_panorama.

    camera: a Camera (or a camN.p path / frame folder).
    trajectory: a Solution (its camera_trajectory is not used: pass it explicitly for camera
        orientations), Trajectory, Truth, (t, q_wxyz) or path. Each frame's orientation is the
        trajectory slerped at the frame's timestamp; frames outside it are skipped (with a warning).
    width_px: panorama width [px], even, in [8, 65536]. Default 1920.
    projection: "equirectangular" (default; height width/2) or "cylindrical" (+-
        cylindrical_max_elevation_deg, default 60).
    blend: "average", "feather" (default) or "multiband" (multiband_num_bands levels, default 5).
    num_threads: 0 = all cores. Camera model as solve()'s camera keywords (camera_model
        "equiangular", hfov_deg 60, vfov_deg 45, focal_length_px 0), and camera_calibration
        as solve()'s: a calibration YAML's camera (or the one beside the frames) unless a camera
        model keyword is given.
    exclude_frames: frame indices not to stitch, each in [0, frames); e.g. a vision Solution's
        frames_dropped, whose camera_trajectory rows are the gyro's bridge or absent (stitch_panorama
        --exclude_frames_from). Default none.
    Returns the panorama (H, W, 4) uint8 RGBA (alpha 255 where a frame contributed), or with
    return_report=True (panorama, report dict: stitch_panorama's report without its file keys,
    from the same writer: projection, blend, width_px, height_px, frames (given), frames_used,
    frames_skipped, skipped_frames, frames_excluded, megapixels, covered_fraction, stitch_time_s,
    megapixels_per_s). The GIL is released; Ctrl-C raises KeyboardInterrupt.
    """
    if not isinstance(camera, Camera):
        camera = load_camera(camera)
    panorama, report = _ext.stitch(
        camera,
        _as_trajectory(trajectory, "trajectory"),
        _int("width_px", width_px),
        _str("projection", projection),
        _str("blend", blend),
        _float("cylindrical_max_elevation_deg", cylindrical_max_elevation_deg),
        _int("multiband_num_bands", multiband_num_bands),
        _int("num_threads", num_threads),
        *_camera_model_keywords(
            "equiangular" if camera_model is None else camera_model,
            60.0 if hfov_deg is None else hfov_deg,
            45.0 if vfov_deg is None else vfov_deg,
            0.0 if focal_length_px is None else focal_length_px,
        ),
        _str("camera_calibration", os.fspath(camera_calibration)),
        any(v is not None for v in (camera_model, hfov_deg, vfov_deg, focal_length_px)),
        _frame_indices("exclude_frames", exclude_frames, len(camera)),
    )
    if report["frames_skipped"] > 0:
        warnings.warn(
            f"{camera.source}: {report['frames_skipped']} of {report['frames']} frames lie outside "
            "the trajectory and were skipped",
            RuntimeWarning,
            stacklevel=2,
        )
    return (panorama, report) if return_report else panorama


def _world(world_image):
    if isinstance(world_image, (str, os.PathLike)):
        path = _path(world_image)
        return load_world_image(path), path
    array = np.asarray(world_image)
    if array.dtype != np.uint8:
        raise ValueError(f"world image: expected uint8 (rows, cols, 3) RGB, got {array.dtype}")
    return np.ascontiguousarray(array), "world image"


def covered_psnr(panorama, world_image, projection="equirectangular", cylindrical_max_elevation_deg=60.0):
    """PSNR of a stitched panorama's covered pixels against the world photograph its frames were
    rendered from (stitch_panorama --reference): the photograph is resampled into the panorama's
    geometry. Returns {"psnr_db", "mse" [levels^2], "covered_pixels", "psnr_aligned_db",
    "alignment_rotation_deg"}: also the PSNR after the one constant rotation of the panorama that
    fits the photograph best, and that rotation (rotation vector [deg]; stitch/quality.h)."""
    world, name = _world(world_image)
    panorama = np.asarray(panorama)
    if panorama.dtype != np.uint8:
        raise ValueError(f"panorama: expected uint8 (H, W, 4) RGBA, got {panorama.dtype}")
    return _ext.covered_psnr(
        np.ascontiguousarray(panorama),
        world,
        _str("projection", projection),
        _float("cylindrical_max_elevation_deg", cylindrical_max_elevation_deg),
        name,
    )


def render_camera_frames(
    world_image,
    trajectory,
    rate_hz=10.0,
    *,
    noise_std=0.0,
    seed=1,
    supersampling=0,
    rows=240,
    cols=320,
    num_threads=0,
    camera_rotation_deg=(0.0, 0.0, 0.0),
    time_offset_s=0.0,
    exposure_s=0.0,
    exposure_subviews=0,
    camera_model="equiangular",
    hfov_deg=60.0,
    vfov_deg=45.0,
    focal_length_px=0.0,
    return_report=False,
):
    """Simulates the course's camera along a trajectory from an equirectangular photograph:
    render_camera_frames, the same frames.

    world_image: a path (load_world_image) or (rows, cols, 3) uint8 RGB, 2:1.
    trajectory: a Solution, Trajectory, Truth, (t, q_wxyz) or path (world <- body).
    rate_hz: frame rate [Hz], default 10; frames at t0 + k / rate_hz.
    noise_std: Gaussian pixel noise [8-bit levels], default 0; seed: its seed (default 1).
    supersampling: samples per pixel per axis, 0 = automatic. rows, cols: frame size (240 x 320).
    camera_rotation_deg: R_body_camera as a rotation vector [deg] (default 0, 0, 0).
    time_offset_s: camera clock minus trajectory clock [s]: frames are stamped t + offset.
    exposure_s: exposure for motion blur [s] (0 = none); exposure_subviews: 0 = automatic.
    Camera model as solve()'s camera keywords. num_threads: 0 = all cores.
    Returns a Camera, or with return_report=True (camera, report dict: render_camera_frames'
    report without its file keys, from the same writer). The GIL is released;
    Ctrl-C raises KeyboardInterrupt.
    """
    world, name = _world(world_image)
    camera, report = _ext.render_camera_frames(
        world,
        _as_trajectory(trajectory, "trajectory"),
        name,
        _float("rate_hz", rate_hz),
        _float("noise_std", noise_std),
        _int("seed", seed, 0, 2**64 - 1),
        _int("supersampling", supersampling),
        _int("rows", rows),
        _int("cols", cols),
        _int("num_threads", num_threads),
        _vector3("camera_rotation_deg", camera_rotation_deg),
        _float("time_offset_s", time_offset_s),
        _float("exposure_s", exposure_s),
        _int("exposure_subviews", exposure_subviews),
        *_camera_model_keywords(camera_model, hfov_deg, vfov_deg, focal_length_px),
    )
    return (camera, report) if return_report else camera
