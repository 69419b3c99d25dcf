// _orientrack: the recording types and the safe readers and writers (io/), and the helpers both
// translation units use. solve, evaluate, stitch and render are in computations.cc.
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <pybind11/stl.h>

#include "camera/simulator.h"
#include "core/camera_frames.h"
#include "core/nd_array.h"
#include "core/units.h"
#include "io/camera_files.h"
#include "io/camera_video.h"
#include "io/csv.h"
#include "io/load.h"
#include "io/pickle.h"
#include "python/src/bindings.h"

namespace orientrack::python {

// ------------------------------------------------------------------------------------------------
// Errors.

void ThrowError(PyObject* type, const std::string& message) {
  // "replace": a message is text even where a file put arbitrary bytes into it.
  PyObject* text = PyUnicode_DecodeUTF8(message.data(), static_cast<Py_ssize_t>(message.size()),
                                        "replace");
  if (text != nullptr) {
    PyErr_SetObject(type, text);
    Py_DECREF(text);
  }
  throw py::error_already_set();
}

void ThrowValueError(const std::string& message) { ThrowError(PyExc_ValueError, message); }

void ThrowFileError(const std::string& path, const std::string& message, bool folder_allowed) {
  PyObject* type = PyExc_ValueError;
  struct stat info;
  if (stat(path.c_str(), &info) != 0) {
    type = errno == ENOENT || errno == ENOTDIR ? PyExc_FileNotFoundError : PyExc_OSError;
  } else if (S_ISDIR(info.st_mode) && !folder_allowed) {
    type = PyExc_IsADirectoryError;
  } else if (access(path.c_str(), R_OK) != 0) {
    type = PyExc_PermissionError;
  }
  ThrowError(type, message);
}

std::string OptionErrorAsKeyword(const std::string& message) {
  const size_t scope = message.find("::");
  const size_t equals = message.find(" = ");
  if (scope == std::string::npos || equals == std::string::npos || equals < scope) return message;
  return message.substr(scope + 2, equals - scope - 2) + "=" + message.substr(equals + 3);
}

// ------------------------------------------------------------------------------------------------
// Arrays.

py::array_t<double> VectorToNumpy(const std::vector<double>& values) {
  py::array_t<double> array(static_cast<py::ssize_t>(values.size()));
  if (!values.empty())
    std::memcpy(array.mutable_data(), values.data(), values.size() * sizeof(double));
  return array;
}

py::array_t<double> Vector3ToNumpy(const Vector3Vector& values, double scale) {
  py::array_t<double> array({static_cast<py::ssize_t>(values.size()), py::ssize_t{3}});
  auto out = array.mutable_unchecked<2>();
  for (size_t k = 0; k < values.size(); ++k) {
    for (int i = 0; i < 3; ++i) out(k, i) = values[k][i] * scale;
  }
  return array;
}

py::array_t<double> QuaternionsToNumpy(const QuaternionVector& q) {
  py::array_t<double> array({static_cast<py::ssize_t>(q.size()), py::ssize_t{4}});
  auto out = array.mutable_unchecked<2>();
  for (size_t k = 0; k < q.size(); ++k) {
    out(k, 0) = q[k].w();
    out(k, 1) = q[k].x();
    out(k, 2) = q[k].y();
    out(k, 3) = q[k].z();
  }
  return array;
}

namespace {

std::string ShapeText(const py::array& array) {
  std::string text = "(";
  for (py::ssize_t d = 0; d < array.ndim(); ++d) {
    text += (d > 0 ? ", " : "") + std::to_string(array.shape(d));
  }
  return text + (array.ndim() == 1 ? ",)" : ")");
}

}  // namespace

std::vector<double> NumpyToVector(const py::array_t<double>& array, const std::string& what) {
  if (array.ndim() != 1) ThrowValueError(what + ": expected shape (N,), got " + ShapeText(array));
  const auto in = array.unchecked<1>();
  std::vector<double> values(static_cast<size_t>(array.shape(0)));
  for (size_t k = 0; k < values.size(); ++k) values[k] = in(k);
  return values;
}

Vector3Vector NumpyToVector3(const py::array_t<double>& array, size_t expected_rows,
                             const std::string& what) {
  if (array.ndim() != 2 || array.shape(1) != 3 ||
      static_cast<size_t>(array.shape(0)) != expected_rows) {
    ThrowValueError(what + ": expected shape (N, 3) with N = " + std::to_string(expected_rows) +
                    " (one row per timestamp), got " + ShapeText(array));
  }
  const auto in = array.unchecked<2>();
  Vector3Vector values(expected_rows);
  for (size_t k = 0; k < expected_rows; ++k)
    values[k] = Eigen::Vector3d(in(k, 0), in(k, 1), in(k, 2));
  return values;
}

Trajectory TrajectoryFromNumpy(const py::array_t<double>& t, const py::array_t<double>& q_wxyz,
                               const std::string& what) {
  Trajectory trajectory;
  trajectory.timestamp_s = NumpyToVector(t, what + ": t");
  const size_t n = trajectory.size();
  if (n < 1) ThrowValueError(what + ": no samples");
  if (q_wxyz.ndim() != 2 || q_wxyz.shape(1) != 4 || static_cast<size_t>(q_wxyz.shape(0)) != n) {
    ThrowValueError(what + ": q_wxyz: expected shape (N, 4) with N = " + std::to_string(n) +
                    " (one row per timestamp), got " + ShapeText(q_wxyz));
  }
  const auto q = q_wxyz.unchecked<2>();
  for (size_t k = 0; k < n; ++k) {
    const double t_s = trajectory.timestamp_s[k];
    if (!std::isfinite(t_s)) ThrowValueError(what + ": t[" + std::to_string(k) + "] is not finite");
    if (k > 0 && !(t_s > trajectory.timestamp_s[k - 1])) {
      char text[160];
      std::snprintf(text, sizeof(text), ": t[%zu] = %.9f s is not after t[%zu] = %.9f s", k, t_s,
                    k - 1, trajectory.timestamp_s[k - 1]);
      ThrowValueError(what + text);
    }
    const Eigen::Quaterniond quaternion(q(k, 0), q(k, 1), q(k, 2), q(k, 3));
    const double norm = quaternion.norm();
    if (!(norm > 1e-9) || !std::isfinite(norm)) {
      ThrowValueError(what + ": q_wxyz[" + std::to_string(k) +
                      "] is not a rotation (zero or not finite)");
    }
    trajectory.q_world_body.push_back(quaternion.normalized());
  }
  return trajectory;
}

// ------------------------------------------------------------------------------------------------
// Ctrl-C.

Interruptible::Interruptible()
    : thread_(std::this_thread::get_id()), last_poll_(std::chrono::steady_clock::now()) {}

Interruptible::~Interruptible() {
  Py_XDECREF(type_);
  Py_XDECREF(value_);
  Py_XDECREF(traceback_);
}

CancelledCallback Interruptible::Callback() {
  return [this] { return Poll(); };
}

bool Interruptible::Poll() {
  if (cancelled_.load()) return true;
  if (std::this_thread::get_id() != thread_) return false;  // a worker: the flag only
  const auto now = std::chrono::steady_clock::now();
  if (now - last_poll_ < std::chrono::milliseconds(20)) return false;
  last_poll_ = now;
  py::gil_scoped_acquire gil;
  if (PyErr_CheckSignals() != 0) {
    PyErr_Fetch(&type_, &value_, &traceback_);
    cancelled_ = true;
  }
  return cancelled_.load();
}

void Interruptible::RethrowIfInterrupted() {
  if (type_ == nullptr) return;
  PyErr_Restore(type_, value_, traceback_);  // steals the references
  type_ = value_ = traceback_ = nullptr;
  throw py::error_already_set();
}

namespace {

// ------------------------------------------------------------------------------------------------
// Arrays of the pickle reader (NdArray) as numpy arrays, without a copy: the array owns the
// NdArray through a capsule.

const char* NumpyFormat(DType dtype) {
  switch (dtype) {
    case DType::kUint8:
      return "uint8";
    case DType::kUint16:
      return "uint16";
    case DType::kInt16:
      return "int16";
    case DType::kInt32:
      return "int32";
    case DType::kInt64:
      return "int64";
    case DType::kFloat32:
      return "float32";
    case DType::kFloat64:
      return "float64";
  }
  return "float64";
}

py::array NdArrayToNumpy(NdArray&& source) {
  auto* owned = new NdArray(std::move(source));
  py::capsule owner(owned, [](void* p) { delete static_cast<NdArray*>(p); });
  const py::ssize_t item = DTypeSize(owned->dtype);
  std::vector<py::ssize_t> shape(owned->shape.begin(), owned->shape.end());
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t stride = item;
  if (owned->fortran_order) {
    for (size_t d = 0; d < shape.size(); ++d) {
      strides[d] = stride;
      stride *= shape[d];
    }
  } else {
    for (size_t d = shape.size(); d-- > 0;) {
      strides[d] = stride;
      stride *= shape[d];
    }
  }
  return py::array(py::dtype(NumpyFormat(owned->dtype)), shape, strides,
                   owned->bytes.empty() ? nullptr : owned->bytes.data(), owner);
}

// A key as Python 3 reads it: UTF-8 (protocol 3+ str), else latin-1 (a Python 2 byte string,
// as pickle.load(f, encoding="latin1") decodes the course's files).
py::str KeyToPython(const std::string& key) {
  PyObject* text = PyUnicode_DecodeUTF8(key.data(), static_cast<Py_ssize_t>(key.size()), nullptr);
  if (text == nullptr) {
    PyErr_Clear();
    text = PyUnicode_DecodeLatin1(key.data(), static_cast<Py_ssize_t>(key.size()), nullptr);
  }
  if (text == nullptr) throw py::error_already_set();
  return py::reinterpret_steal<py::str>(text);
}

py::dict ArraysToDict(ArrayDict&& arrays) {
  py::dict result;
  for (auto& [key, array] : arrays) result[KeyToPython(key)] = NdArrayToNumpy(std::move(array));
  return result;
}

// ------------------------------------------------------------------------------------------------
// Camera frames: the recording holds uint8 (rows, cols, 3, K); Python sees (K, rows, cols, 3), a
// read-only view with strides into it (no copy).

py::array CameraFramesView(py::object self) {
  const PyCamera& holder = self.cast<const PyCamera&>();
  const NdArray& frames = holder.camera.frames;
  if (frames.Rank() != 4 || frames.dtype != DType::kUint8) {
    ThrowValueError(holder.camera.source + ": frames: expected uint8 (rows, cols, 3, K)");
  }
  const py::ssize_t rows = frames.shape[0], cols = frames.shape[1], k = frames.shape[3];
  std::vector<py::ssize_t> strides;
  if (frames.fortran_order) {  // offset = r + rows * (c + cols * (ch + 3 * k))
    strides = {rows * cols * 3, 1, rows, rows * cols};
  } else {  // offset = ((r * cols + c) * 3 + ch) * K + k
    strides = {1, cols * 3 * k, 3 * k, k};
  }
  py::array view(py::dtype("uint8"), {k, rows, cols, py::ssize_t{3}}, strides, frames.bytes.data(),
                 self);
  view.attr("setflags")(py::arg("write") = false);
  return view;
}

PyCamera CameraFromHwck(const py::array_t<uint8_t, py::array::c_style>& frames_hwck,
                        const py::array_t<double>& t, const std::string& source) {
  if (frames_hwck.ndim() != 4 || frames_hwck.shape(2) != 3 || frames_hwck.shape(0) < 1 ||
      frames_hwck.shape(1) < 1 || frames_hwck.shape(3) < 1) {
    ThrowValueError(source + ": frames: expected uint8 (K, rows, cols, 3) with K, rows, cols >= 1");
  }
  const std::vector<double> timestamps = NumpyToVector(t, source + ": t");
  const int64_t k = frames_hwck.shape(3);
  if (static_cast<int64_t>(timestamps.size()) != k) {
    ThrowValueError(source + ": t: expected " + std::to_string(k) +
                    " timestamps (one per frame), got " + std::to_string(timestamps.size()));
  }
  for (size_t j = 0; j < timestamps.size(); ++j) {
    if (!std::isfinite(timestamps[j])) {
      ThrowValueError(source + ": t: timestamp of frame " + std::to_string(j) + " is not finite");
    }
    if (j > 0 && !(timestamps[j] > timestamps[j - 1])) {
      ThrowValueError(source + ": t: timestamp of frame " + std::to_string(j) +
                      " is not after the previous frame's (frames in order, each once)");
    }
  }
  PyCamera holder;
  holder.camera = MakeCameraRecording(static_cast<int>(frames_hwck.shape(0)),
                                      static_cast<int>(frames_hwck.shape(1)), k);
  std::memcpy(holder.camera.frames.bytes.data(), frames_hwck.data(),
              holder.camera.frames.bytes.size());
  holder.camera.timestamp_s = timestamps;
  holder.camera.source = source;
  return holder;
}

py::array_t<uint8_t> MatToNumpy(const cv::Mat& mat) {
  const cv::Mat continuous = mat.isContinuous() ? mat : mat.clone();
  py::array_t<uint8_t> array({static_cast<py::ssize_t>(mat.rows),
                              static_cast<py::ssize_t>(mat.cols),
                              static_cast<py::ssize_t>(mat.channels())});
  std::memcpy(array.mutable_data(), continuous.data, continuous.total() * continuous.elemSize());
  return array;
}

}  // namespace

py::array_t<double> Vec3ToNumpy(const Eigen::Vector3d& v) {
  py::array_t<double> array(3);
  for (int i = 0; i < 3; ++i) array.mutable_at(i) = v[i];
  return array;
}

void RegisterTypesAndIo(py::module_& m) {
  // ----------------------------------------------------------------------------------------------
  py::class_<PyRecording>(m, "Recording")
      .def_static(
          "_from_arrays",
          [](const py::array_t<double>& t, const py::array_t<double>& gyro_rad_s,
             const py::array_t<double>& accel_m_s2, const std::string& source) {
            ImuRecording si;
            si.source = source;
            si.timestamp_s = NumpyToVector(t, source + ": t");
            si.gyro_rad_s = NumpyToVector3(gyro_rad_s, si.size(), source + ": gyro_rad_s");
            si.accel_g = NumpyToVector3(accel_m_s2, si.size(), source + ": accel_m_s2");
            // As ReadImuCsv converts an IMU CSV's m/s^2, then LoadImu's CSV path.
            for (Eigen::Vector3d& a : si.accel_g) a /= kStandardGravityMS2;
            PyRecording recording;
            std::string error;
            if (!CalibrateSiImu(si, StaticDetectorOptions(), "t", &recording.imu,
                                &recording.calibration, &error)) {
              ThrowValueError(error);
            }
            return recording;
          },
          py::arg("t"), py::arg("gyro_rad_s"), py::arg("accel_m_s2"), py::arg("source"))
      .def("__len__", [](const PyRecording& r) { return r.imu.size(); })
      .def_property_readonly(
          "t", [](const PyRecording& r) { return VectorToNumpy(r.imu.timestamp_s); },
          "Timestamps (N,) [s], strictly increasing (the sensor preset's "
          "latency subtracted).")
      .def_property_readonly(
          "gyro_rad_s", [](const PyRecording& r) { return Vector3ToNumpy(r.imu.gyro_rad_s); },
          "Angular rate (N, 3) in the body frame [rad/s], the zero-rate level removed.")
      .def_property_readonly(
          "accel_m_s2",
          [](const PyRecording& r) { return Vector3ToNumpy(r.imu.accel_g, kStandardGravityMS2); },
          "Specific force (N, 3) in the body frame [m/s^2] (+9.80665 on z when level at rest).")
      .def_property_readonly(
          "accel_g", [](const PyRecording& r) { return Vector3ToNumpy(r.imu.accel_g); },
          "Specific force (N, 3) in the body frame [g].")
      .def_property_readonly(
          "source", [](const PyRecording& r) { return r.imu.source; },
          "The file it was read from (or from_arrays' source).")
      .def_property_readonly(
          "sensor", [](const PyRecording& r) { return r.calibration.sensor; },
          "Calibration preset used: ece276a, si or broad.")
      .def_property_readonly(
          "rest_found", [](const PyRecording& r) { return r.calibration.static_period.found; },
          "Whether a rest was found to measure the gyro's zero-rate level on.")
      .def_property_readonly(
          "static_period_s",
          [](const PyRecording& r) { return r.calibration.static_period.duration_s; },
          "Duration of that rest [s] (0 without one).")
      .def_property_readonly(
          "static_period_start_s",
          [](const PyRecording& r) { return r.calibration.static_period.start_s; },
          "Where the rest starts, after the first sample [s].")
      .def_property_readonly(
          "gyro_zero_rate_level_rad_s",
          [](const PyRecording& r) {
            return Vec3ToNumpy(r.calibration.gyro_zero_rate_level_rad_s);
          },
          "(3,): the gyro level removed by calibration, body frame [rad/s].")
      .def_property_readonly(
          "gravity_imu_g",
          [](const PyRecording& r) { return Vec3ToNumpy(r.calibration.gravity_imu_g); },
          "(3,): mean accelerometer over the rest, body frame [g].")
      .def_property_readonly(
          "samples_in", [](const PyRecording& r) { return r.calibration.samples_in; },
          "Samples in the input, before duplicates were dropped.")
      .def_property_readonly(
          "duplicates_dropped",
          [](const PyRecording& r) { return r.calibration.duplicates_dropped; },
          "Samples dropped for repeating the previous timestamp.")
      .def_property_readonly(
          "gaps", [](const PyRecording& r) { return r.calibration.gaps; },
          "Intervals longer than 5 median intervals.")
      .def_property_readonly(
          "max_gap_s", [](const PyRecording& r) { return r.calibration.max_gap_s; },
          "Longest interval between samples [s].")
      .def_property_readonly(
          "median_dt_s", [](const PyRecording& r) { return r.calibration.median_dt_s; },
          "Median sampling interval [s].");

  // ----------------------------------------------------------------------------------------------
  py::class_<PyTruth>(m, "Truth")
      .def_static(
          "_from_trajectory",
          [](const PyTrajectory& t) {
            return PyTruth{GroundTruthFromTrajectory(t.trajectory, t.source)};
          },
          py::arg("trajectory"))
      .def("__len__", [](const PyTruth& t) { return t.truth.size(); })
      .def_property_readonly(
          "t", [](const PyTruth& t) { return VectorToNumpy(t.truth.timestamp_s); },
          "Timestamps (N,) [s].")
      .def_property_readonly(
          "q_wxyz", [](const PyTruth& t) { return QuaternionsToNumpy(t.truth.q_world_body); },
          "Orientations (N, 4), world <- body, Hamilton, w first; identity where not valid.")
      .def_property_readonly(
          "valid",
          [](const PyTruth& t) {
            py::array_t<bool> valid(static_cast<py::ssize_t>(t.truth.valid.size()));
            for (size_t k = 0; k < t.truth.valid.size(); ++k)
              valid.mutable_at(k) = t.truth.valid[k] != 0;
            return valid;
          },
          "(N,) bool: False where the file's sample is NaN, zero or not a rotation.")
      .def_property_readonly(
          "scored",
          [](const PyTruth& t) {
            py::array_t<bool> scored(static_cast<py::ssize_t>(t.truth.scored.size()));
            for (size_t k = 0; k < t.truth.scored.size(); ++k)
              scored.mutable_at(k) = t.truth.scored[k] != 0;
            return scored;
          },
          "(N,) bool: the samples error figures count (BROAD's movement mask; else = valid).")
      .def_property_readonly("source", [](const PyTruth& t) { return t.truth.source; });

  // ----------------------------------------------------------------------------------------------
  py::class_<PyTrajectory>(m, "Trajectory")
      .def_static(
          "_from_arrays",
          [](const py::array_t<double>& t, const py::array_t<double>& q_wxyz,
             const std::string& source) {
            return PyTrajectory{TrajectoryFromNumpy(t, q_wxyz, source), source};
          },
          py::arg("t"), py::arg("q_wxyz"), py::arg("source"))
      .def_static(
          "_from_truth",
          [](const PyTruth& truth) {
            PyTrajectory result;
            std::string error;
            if (!TrajectoryFromGroundTruth(truth.truth, &result.trajectory, &error))
              ThrowValueError(error);
            result.source = truth.truth.source;
            return result;
          },
          py::arg("truth"))
      .def("__len__", [](const PyTrajectory& t) { return t.trajectory.size(); })
      .def_property_readonly(
          "t", [](const PyTrajectory& t) { return VectorToNumpy(t.trajectory.timestamp_s); },
          "Timestamps (N,) [s], strictly increasing.")
      .def_property_readonly(
          "q_wxyz",
          [](const PyTrajectory& t) { return QuaternionsToNumpy(t.trajectory.q_world_body); },
          "Orientations (N, 4), world <- body, Hamilton, w first, unit norm.")
      .def(
          "repair_late_stamps",
          [](const PyTrajectory& t) {
            PyTrajectory repaired = t;
            const size_t moved = RepairLateTimestamps(&repaired.trajectory);
            return py::make_tuple(repaired, moved);
          },
          "(trajectory, moved): a copy with its late stamps put back on its period (a logger "
          "stamps late, never early; the tools' --repair_late_stamps), and how many moved.")
      .def_property_readonly("source", [](const PyTrajectory& t) { return t.source; });

  // ----------------------------------------------------------------------------------------------
  py::class_<PyCamera>(m, "Camera")
      .def_static("_from_hwck", &CameraFromHwck, py::arg("frames_hwck"), py::arg("t"),
                  py::arg("source"))
      .def("__len__", [](const PyCamera& c) { return c.camera.NumFrames(); })
      .def_property_readonly("frames", &CameraFramesView,
                             "Frames (K, rows, cols, 3) uint8 RGB: a read-only view into the "
                             "recording (the course's files store (rows, cols, 3, K)).")
      .def_property_readonly(
          "t", [](const PyCamera& c) { return VectorToNumpy(c.camera.timestamp_s); },
          "Frame timestamps (K,) [s], on the camera's clock.")
      .def_property_readonly("rows", [](const PyCamera& c) { return c.camera.frames.shape[0]; })
      .def_property_readonly("cols", [](const PyCamera& c) { return c.camera.frames.shape[1]; })
      .def_property_readonly("source", [](const PyCamera& c) { return c.camera.source; });

  // ----------------------------------------------------------------------------------------------
  // Readers: LoadImu, LoadGroundTruth, LoadTrajectory, LoadCameraFrames, ReadPickleFile.
  m.def(
      "load_imu",
      [](const std::string& path, const std::string& sensor) {
        if (!IsSensorChoice(sensor)) {
          ThrowValueError("sensor=" + sensor + ": must be " + kSensorChoices);
        }
        PyRecording recording;
        std::string error;
        bool ok;
        {
          py::gil_scoped_release release;
          ok = LoadImu(path, sensor, StaticDetectorOptions(), &recording.imu,
                       &recording.calibration, &error);
        }
        if (!ok) ThrowFileError(path, error);
        return recording;
      },
      py::arg("path"), py::arg("sensor"));
  m.def(
      "load_truth",
      [](const std::string& path) {
        PyTruth truth;
        std::string error;
        bool ok;
        {
          py::gil_scoped_release release;
          ok = LoadGroundTruth(path, &truth.truth, &error);
        }
        if (!ok) ThrowFileError(path, error);
        return truth;
      },
      py::arg("path"));
  m.def(
      "load_trajectory",
      [](const std::string& path) {
        PyTrajectory trajectory;
        trajectory.source = path;
        std::string error;
        bool ok;
        {
          py::gil_scoped_release release;
          ok = LoadTrajectory(path, &trajectory.trajectory, &error);
        }
        if (!ok) ThrowFileError(path, error);
        return trajectory;
      },
      py::arg("path"));
  m.def(
      "load_camera",
      [](const std::string& path, const std::string& timestamps) {
        PyCamera camera;
        std::string error;
        bool ok;
        {
          py::gil_scoped_release release;
          // A video is decoded whole: Python's frames are one numpy array.
          ok = LoadCameraFrames(path, timestamps, &camera.camera, &error) &&
               DecodeAllFrames(&camera.camera, &error);
        }
        if (!ok) ThrowFileError(path, error, /*folder_allowed=*/true);
        if (camera.camera.source.empty()) camera.camera.source = path;
        return camera;
      },
      py::arg("path"), py::arg("timestamps") = "");
  m.def(
      "load_pickle",
      [](const std::string& path) {
        ArrayDict arrays;
        std::string error;
        bool ok;
        {
          py::gil_scoped_release release;
          ok = ReadPickleFile(path, &arrays, &error);
        }
        if (!ok) ThrowFileError(path, error);
        return ArraysToDict(std::move(arrays));
      },
      py::arg("path"));
  m.def(
      "loads_pickle",
      [](const py::bytes& data, const std::string& name) {
        ArrayDict arrays;
        std::string error;
        const std::string_view bytes = data;
        bool ok;
        {
          py::gil_scoped_release release;
          ok = ParsePickle(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), name,
                           &arrays, &error);
        }
        if (!ok) ThrowValueError(error);
        return ArraysToDict(std::move(arrays));
      },
      py::arg("data"), py::arg("name"));
  m.def(
      "load_world_image",
      [](const std::string& path) {
        cv::Mat world;
        std::string error;
        bool ok;
        {
          py::gil_scoped_release release;
          ok = camera::LoadWorldImage(path, &world, &error);
        }
        if (!ok) ThrowFileError(path, error);
        return MatToNumpy(world);
      },
      py::arg("path"));

  // ----------------------------------------------------------------------------------------------
  // Writers (atomic: temporary file + rename, as the tools write).
  m.def(
      "save_trajectory",
      [](const std::string& path, const PyTrajectory& trajectory, const std::string& format_name) {
        TrajectoryCsvFormat format;
        if (!ParseTrajectoryCsvFormat(format_name, &format)) {
          ThrowValueError("format=" + format_name +
                          ": must be quaternion, euler_zyx_deg or rotation_matrix");
        }
        std::string error;
        if (!WriteTrajectoryCsv(path, trajectory.trajectory, format, &error)) {
          ThrowError(PyExc_OSError, error);
        }
      },
      py::arg("path"), py::arg("trajectory"), py::arg("format"));
  m.def(
      "save_camera",
      [](const std::string& path, const PyCamera& camera, bool folder) {
        std::string error;
        bool ok;
        {
          py::gil_scoped_release release;
          const bool video = !folder && HasVideoExtension(path);
          ok = folder  ? WriteCameraFolder(path, camera.camera, &error)
               : video ? WriteCameraVideo(path, VideoTimestampsPath(path),
                                          camera.camera, &error)
                       : WriteCameraPickle(path, camera.camera, &error);
        }
        if (!ok) ThrowError(PyExc_OSError, error);
      },
      py::arg("path"), py::arg("camera"), py::arg("folder"));
}

}  // namespace orientrack::python

PYBIND11_MODULE(_orientrack, m) {
  m.doc() = "orientrack's C++ libraries (use the orientrack package, not this module)";
  orientrack::python::RegisterTypesAndIo(m);
  orientrack::python::RegisterComputations(m);
}
