// What the two translation units of the _orientrack module share: the Python-side holders of the
// libraries' recording types, array conversions, errors as Python exceptions, and Ctrl-C.
//
// The module is a thin layer: every computation is a library call (the same ones the tools make);
// this code only converts numpy arrays to the libraries' types and back, and errors to exceptions.
#ifndef ORIENTRACK_PYTHON_SRC_BINDINGS_H_
#define ORIENTRACK_PYTHON_SRC_BINDINGS_H_

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "core/calibration.h"
#include "core/cancellation.h"
#include "core/recordings.h"

namespace orientrack::python {

namespace py = pybind11;

// A calibrated IMU recording (load_imu, Recording.from_arrays) with what calibration found.
struct PyRecording {
  ImuRecording imu;
  CalibrationReport calibration;
};

// Ground truth (load_truth): every sample, with its valid and scored flags.
struct PyTruth {
  GroundTruth truth;
};

// An orientation trajectory (world <- body): a solve's output, load_trajectory, from_arrays.
struct PyTrajectory {
  Trajectory trajectory;
  std::string source;  // the file, or what made it ("solve of imuRaw1.p", "arrays")
};

// Camera frames (load_camera, render_camera_frames, Camera.from_arrays).
struct PyCamera {
  CameraRecording camera;
};

// `type` (a Python exception class) with `message`, decoded as UTF-8 with replacement.
[[noreturn]] void ThrowError(PyObject* type, const std::string& message);
// ValueError with `message` (one line, as the tools print it after "tool: error: ").
[[noreturn]] void ThrowValueError(const std::string& message);
// A reader's failure on `path`: FileNotFoundError when the path does not exist, IsADirectoryError
// for a folder where a file was expected, PermissionError when it cannot be read, else
// ValueError (the content is bad). The message is the reader's, which names the file.
[[noreturn]] void ThrowFileError(const std::string& path, const std::string& message,
                                 bool folder_allowed = false);
// An options struct's IsValid() message "Type::field = value: rule" as the keyword's words
// "field=value: rule" (what the tools print as "--field=value: rule").
std::string OptionErrorAsKeyword(const std::string& message);

// numpy <-> the libraries' vectors. Inputs are float64 arrays (the Python layer converts with
// numpy.asarray); `what` names the argument in messages.
py::array_t<double> VectorToNumpy(const std::vector<double>& values);
py::array_t<double> Vector3ToNumpy(const Vector3Vector& values, double scale = 1.0);
py::array_t<double> QuaternionsToNumpy(const QuaternionVector& q);  // (N, 4) w, x, y, z
std::vector<double> NumpyToVector(const py::array_t<double>& array, const std::string& what);
// (N, 3) with N = expected_rows.
Vector3Vector NumpyToVector3(const py::array_t<double>& array, size_t expected_rows,
                             const std::string& what);
// A trajectory from t (N,) and q_wxyz (N, 4): t finite and strictly increasing, quaternions finite
// with a norm above 1e-9 (normalised), N >= 1. ValueError naming the sample otherwise.
Trajectory TrajectoryFromNumpy(const py::array_t<double>& t, const py::array_t<double>& q_wxyz,
                               const std::string& what);

// Ctrl-C while a library call runs with the GIL released: its CancelledCallback polls Python's
// signal handlers (PyErr_CheckSignals, under the GIL for a moment) from the calling thread, at
// most every 20 ms; calls from the library's worker threads read the flag only. When a handler
// raised (KeyboardInterrupt for SIGINT), the call is cancelled and RethrowIfInterrupted raises
// that exception once the call has returned. Construct and rethrow with the GIL held.
class Interruptible {
 public:
  Interruptible();
  ~Interruptible();
  Interruptible(const Interruptible&) = delete;
  Interruptible& operator=(const Interruptible&) = delete;
  CancelledCallback Callback();
  bool interrupted() const { return cancelled_.load(); }
  void RethrowIfInterrupted();

 private:
  bool Poll();
  const std::thread::id thread_;
  std::atomic<bool> cancelled_{false};
  std::chrono::steady_clock::time_point last_poll_;
  PyObject* type_ = nullptr;
  PyObject* value_ = nullptr;
  PyObject* traceback_ = nullptr;
};

// The second translation unit: solve, evaluate, stitch, render.
void RegisterComputations(py::module_& module);

}  // namespace orientrack::python

#endif  // ORIENTRACK_PYTHON_SRC_BINDINGS_H_
