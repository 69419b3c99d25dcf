// calibrate_imu --imu=PATH[,PATH...] [--sensor=auto|ece276a|si|broad] [--out=device.json]
//
// Loads IMU recordings (pickle, MATLAB v5 or CSV), detects each one's static period and prints the
// calibration: one report for a single file, a table (the seed report's Table I layout) for
// several. With --out, the recordings (all of one device, one sensor preset) are also solved
// jointly for the device's sensor errors (CalibrateDevice, estimator/device_calibration.h: gyro
// scale, non-orthogonality and, where its prior sigma is > 0, rotation; the accelerometer errors
// where theirs are > 0), which are printed with their standard deviations and written to --out
// (write-then-rename) for solve_trajectory --calibration. The estimator flags (same names as
// solve_trajectory's) set the priors. Exit 0 on success, 1 on a bad file, 2 on bad flags.
#include <gflags/gflags.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/calibration.h"
#include "core/sha256.h"
#include "estimator/device_calibration.h"
#include "io/json.h"
#include "io/load.h"
#include "tools/cli.h"
#include "tools/estimator_flags.h"
#include "tools/interrupt.h"
#include "tools/output_paths.h"
#include "tools/tool_flags.h"

#ifndef ORIENTRACK_VERSION
#define ORIENTRACK_VERSION "unknown"
#endif

DEFINE_string(imu, "",
              "IMU recording(s), comma separated: imuRawN.p / .mat (raw counts), a BROAD "
              "trial .mat, or a CSV t,gx,gy,gz,ax,ay,az (s, rad/s, m/s^2).");
DEFINE_string(sensor, "auto",
              "Sensor preset: auto (ece276a for raw counts, si otherwise), ece276a (course raw "
              "counts), si (rad/s, m/s^2) or broad (si with the BROAD IMU's 2.5 ms latency).");
DEFINE_double(window_s, orientrack::StaticDetectorOptions().window_s,
              "Static detector: window length for the rolling standard deviations [s].");
DEFINE_double(max_gyro_std_rad_s, orientrack::StaticDetectorOptions().max_gyro_std_rad_s,
              "Static detector: largest gyro standard deviation of a static window [rad/s].");
DEFINE_double(max_accel_std_g, orientrack::StaticDetectorOptions().max_accel_std_g,
              "Static detector: largest accelerometer standard deviation of a static window [g].");
DEFINE_double(min_static_s, orientrack::StaticDetectorOptions().min_static_s,
              "Static detector: shortest acceptable static period [s].");
DEFINE_double(max_start_s, orientrack::StaticDetectorOptions().max_start_s,
              "Static detector: a rest beginning within this time of the start is preferred; otherwise the longest rest anywhere [s].");
DEFINE_string(out, "",
              "Device calibration JSON to write: the recordings' shared gyro (and accelerometer) "
              "errors estimated jointly, with their standard deviations, for solve_trajectory "
              "--calibration. Empty = the report only.");
DEFINE_double(observed_sigma_ratio, orientrack::DeviceCalibrationOptions().observed_sigma_ratio,
              "--out: an error parameter counts as observed when its posterior sigma is below "
              "this fraction of its prior sigma; otherwise it is written as zero, not estimated.");
DEFINE_int32(calibration_iterations, orientrack::DeviceCalibrationOptions().max_num_iterations,
             "--out: iteration cap of the joint solve.");

namespace orientrack {
namespace {

constexpr char kTool[] = "calibrate_imu";

std::string BaseName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

struct Result {
  std::string path;
  SensorDescription sensor;
  CalibrationReport report;
  ImuRecording imu;  // kept for --out
};

// Bias in counts per body axis: accel x, y, z then gyro x, y, z (file rows via the preset).
Eigen::Matrix<double, 6, 1> BodyBiasCounts(const Result& result) {
  Eigen::Matrix<double, 6, 1> body;
  for (int axis = 0; axis < 3; ++axis) {
    body[axis] = result.report.bias_counts[result.sensor.accel_row[axis]];
    body[3 + axis] = result.report.bias_counts[result.sensor.gyro_row[axis]];
  }
  return body;
}

void PrintReport(const Result& result) {
  const CalibrationReport& r = result.report;
  std::printf("file:            %s\n", result.path.c_str());
  std::printf("sensor:          %s\n", r.sensor.c_str());
  std::printf("samples:         %zu (duplicates dropped: %zu)\n", r.samples_in,
              r.duplicates_dropped);
  std::printf("median dt:       %.6f s (%.2f Hz)\n", r.median_dt_s,
              r.median_dt_s > 0 ? 1.0 / r.median_dt_s : 0.0);
  std::printf("gaps (> %.0fx dt): %zu, longest interval %.4f s\n", kGapFactor, r.gaps, r.max_gap_s);
  if (r.static_period.found) {
    std::printf("rest:            samples [%zu, %zu), %.3f s, starting %.3f s into the log\n",
                r.static_period.begin, r.static_period.end, r.static_period.duration_s,
                r.static_period.start_s);
  } else {
    std::printf("rest:            none (nominal zero-rate and zero-g levels used)\n");
  }
  if (!result.sensor.si_units) {
    const Eigen::Matrix<double, 6, 1> body = BodyBiasCounts(result);
    std::printf("bias [counts]:   Ax %.2f  Ay %.2f  Az %.2f  Wx %.2f  Wy %.2f  Wz %.2f\n", body[0],
                body[1], body[2], body[3], body[4], body[5]);
    std::printf("  (file rows:    ");
    for (int row = 0; row < 6; ++row) std::printf("%s%.2f", row ? "  " : "", r.bias_counts[row]);
    std::printf(")\n");
  }
  std::printf("gyro zero rate:  %.6f %.6f %.6f rad/s (body x y z)\n",
              r.gyro_zero_rate_level_rad_s.x(), r.gyro_zero_rate_level_rad_s.y(),
              r.gyro_zero_rate_level_rad_s.z());
  std::printf("static accel:    %.5f %.5f %.5f g (body x y z)\n", r.gravity_imu_g.x(),
              r.gravity_imu_g.y(), r.gravity_imu_g.z());
}

void PrintTable(const std::vector<Result>& results) {
  std::printf(
      "Bias per axis in raw counts (body axes: Ax Ay Az Wx Wy Wz; si recordings: -), "
      "gyro zero-rate level removed [mrad/s], static period from the detector.\n");
  int width = 9;
  for (const Result& result : results) {
    width = std::max(width, static_cast<int>(BaseName(result.path).size()));
  }
  std::printf("%-*s %8s %7s %8s %8s %8s %8s %8s %8s %8s %5s %5s %9s %9s %9s\n", width, "recording",
              "static[s]", "samples", "Ax", "Ay", "Az", "Wx", "Wy", "Wz", "dt[ms]", "dup", "gaps",
              "gx_zero", "gy_zero", "gz_zero");
  for (const Result& result : results) {
    const CalibrationReport& r = result.report;
    std::printf("%-*s %8.2f %7zu", width, BaseName(result.path).c_str(), r.static_period.duration_s,
                r.static_period.end - r.static_period.begin);
    if (result.sensor.si_units) {
      for (int i = 0; i < 6; ++i) std::printf(" %8s", "-");
    } else {
      const Eigen::Matrix<double, 6, 1> body = BodyBiasCounts(result);
      for (int i = 0; i < 6; ++i) std::printf(" %8.2f", body[i]);
    }
    std::printf(" %8.3f %5zu %5zu %9.2f %9.2f %9.2f\n", 1e3 * r.median_dt_s, r.duplicates_dropped,
                r.gaps, 1e3 * r.gyro_zero_rate_level_rad_s.x(),
                1e3 * r.gyro_zero_rate_level_rad_s.y(), 1e3 * r.gyro_zero_rate_level_rad_s.z());
  }
}

const char* const kThetaNames[9] = {"scale x",           "scale y",           "scale z",
                                    "non-orthogonal xy", "non-orthogonal xz", "non-orthogonal yz",
                                    "rotation xy",       "rotation xz",       "rotation yz"};
const char* const kAccelNames[6] = {"bias x [g]",  "bias y [g]",  "bias z [g]",
                                    "scale x", "scale y", "scale z"};

void PrintDeviceCalibration(const DeviceCalibration& c) {
  std::printf("device calibration (sensor %s, %zu recordings):\n", c.sensor.c_str(),
              c.recordings.size());
  const Eigen::Matrix<double, 9, 1> sigma = c.GyroErrorSigma();
  std::printf("  %-20s %12s %12s %12s %12s\n", "gyro theta", "value", "sigma", "spread",
              "prior sigma");
  for (int k = 0; k < 9; ++k) {
    if (c.gyro_error_prior_sigma[k] <= 0) continue;
    std::printf("  %-20s %12.6f %12.6f %12.6f %12.6f%s\n", kThetaNames[k], c.gyro_error_theta[k],
                sigma[k], c.gyro_error_spread[k], c.gyro_error_prior_sigma[k],
                c.gyro_error_estimated[k] ? "" : "  not observed: set to 0");
  }
  for (int k = 0; k < 6; ++k) {
    if (c.accel_error_prior_sigma[k] <= 0) continue;
    std::printf("  accel %-14s %12.6f %12.6f %12s %12.6f%s\n", kAccelNames[k], c.accel_error[k],
                c.accel_error_sigma[k], "-", c.accel_error_prior_sigma[k],
                c.accel_error_estimated[k] ? "" : "  not observed: set to 0");
  }
}

// --out: the joint solve over the loaded recordings, printed and written.
int WriteDeviceCalibration(const std::vector<Result>& results) {
  const std::string& sensor = results.front().report.sensor;
  std::vector<DeviceRecording> recordings;
  for (const Result& result : results) {
    if (result.report.sensor != sensor) {
      return Fail(kTool, result.path + ": sensor '" + result.report.sensor + "', but " +
                             results.front().path + " is '" + sensor +
                             "': a device calibration is for the recordings of one device");
    }
    DeviceRecording recording;
    recording.name = result.path;
    recording.imu = &result.imu;
    std::string flag_error;
    if (!EstimatorOptionsFromFlags(sensor, &recording.options, &flag_error,
                                   result.report.static_period.found)) {
      return FailOptions(kTool, flag_error);
    }
    recordings.push_back(std::move(recording));
  }
  DeviceCalibrationOptions options;
  options.observed_sigma_ratio = FLAGS_observed_sigma_ratio;
  options.max_num_iterations = FLAGS_calibration_iterations;
  options.cancelled = InterruptRequested;
  std::string error;
  if (!options.IsValid(&error)) return FailOptions(kTool, error);
  size_t samples = 0;
  for (const Result& result : results) samples += result.imu.size();
  std::fprintf(stderr, "%s: joint solve over %zu recordings (%zu samples), sensor %s\n", kTool,
               results.size(), samples, sensor.c_str());
  DeviceCalibration calibration;
  if (!CalibrateDevice(recordings, sensor, options, &calibration, nullptr, &error,
                       [](int iteration, double cost) {
                         std::fprintf(stderr, "%s: iteration %3d  cost %.6e\n", kTool, iteration,
                                      cost);
                       })) {
    if (InterruptRequested()) return FailInterrupted(kTool);
    return Fail(kTool, error);
  }
  calibration.tool_version = std::string(kTool) + " " + ORIENTRACK_VERSION;
  // The file names and contents, not this machine's folders.
  calibration.recordings.clear();
  for (const Result& result : results) {
    std::string hex;
    if (!Sha256OfFile(result.path, &hex, &error)) return Fail(kTool, error);
    calibration.recordings.push_back(BaseName(result.path));
    calibration.recording_sha256.push_back(hex);
  }
  PrintDeviceCalibration(calibration);
  if (!WriteFileAtomically(FLAGS_out, JsonToText(ToJson(calibration), false) + "\n", &error)) {
    return Fail(kTool, error);
  }
  std::fprintf(stderr, "%s: wrote %s\n", kTool, FLAGS_out.c_str());
  return 0;
}

int Run() {
  if (FLAGS_imu.empty()) return FailFlag(kTool, "imu", FLAGS_imu, "required (one or more paths)");
  const std::vector<std::string> paths = SplitCommaList(FLAGS_imu);
  for (const std::string& path : paths) {
    if (path.empty()) return FailFlag(kTool, "imu", FLAGS_imu, "empty path in the list");
  }
  if (!IsSensorChoice(FLAGS_sensor)) {
    return FailFlag(kTool, "sensor", FLAGS_sensor, std::string("must be ") + kSensorChoices);
  }
  if (const int status = CheckOutputFileFlag(kTool, "out", FLAGS_out); status != 0) return status;
  {
    // Checked before any recording is read, in the flags' words.
    DeviceCalibrationOptions options;
    options.observed_sigma_ratio = FLAGS_observed_sigma_ratio;
    options.max_num_iterations = FLAGS_calibration_iterations;
    std::string error;
    if (!options.IsValid(&error)) {
      if (error.find("max_num_iterations") != std::string::npos) {
        return FailFlag(kTool, "calibration_iterations",
                        std::to_string(FLAGS_calibration_iterations), "must be in [1, 100000]");
      }
      return FailOptions(kTool, error);
    }
  }
  std::vector<FileFlag> inputs;
  for (const std::string& path : paths) inputs.push_back({"imu", path});
  if (const int status = CheckOutputsAreNotInputs(kTool, inputs, {{"out", FLAGS_out}});
      status != 0) {
    return status;
  }
  StaticDetectorOptions options;
  options.window_s = FLAGS_window_s;
  options.max_gyro_std_rad_s = FLAGS_max_gyro_std_rad_s;
  options.max_accel_std_g = FLAGS_max_accel_std_g;
  options.min_static_s = FLAGS_min_static_s;
  options.max_start_s = FLAGS_max_start_s;
  std::string error;
  if (!options.IsValid(&error)) {
    return FailOptions(kTool, error);
  }

  std::vector<Result> results;
  for (const std::string& path : paths) {
    if (InterruptRequested()) return FailInterrupted(kTool);
    Result result;
    result.path = path;
    ImuRecording imu;
    if (!LoadImu(path, FLAGS_sensor, options, &imu, &result.report, &error)) {
      return Fail(kTool, error);
    }
    if (!FLAGS_out.empty()) result.imu = std::move(imu);
    if (!SensorPreset(result.report.sensor, &result.sensor)) {
      return Fail(kTool, path + ": unknown sensor '" + result.report.sensor + "'");
    }
    results.push_back(result);
  }
  if (results.size() == 1) {
    PrintReport(results[0]);
  } else {
    PrintTable(results);
  }
  if (!FLAGS_out.empty()) {
    std::fflush(stdout);
    if (const int status = WriteDeviceCalibration(results); status != 0) return status;
  }
  std::fflush(stdout);
  return std::ferror(stdout) ? Fail(kTool, "cannot write to stdout") : 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(orientrack::kTool,
                             "calibrate_imu --imu=PATH[,PATH...] [--sensor=auto|ece276a|si|broad] "
                             "[--out=device.json]",
                             "calibrate_imu", &argc, &argv);
  return orientrack::RunTool(orientrack::kTool, [] { return orientrack::Run(); });
}
