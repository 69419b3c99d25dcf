// calibrate_imu --imu=PATH[,PATH...] [--sensor=auto|ece276a|si|broad]
//
// Loads IMU recordings (pickle, MATLAB v5 or CSV), detects each one's static period and prints the
// calibration: one report for a single file, a table (the seed report's Table I layout) for
// several. Exit 0 on success, 1 on a bad file, 2 on bad flags.
#include <gflags/gflags.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "io/load.h"
#include "tools/cli.h"
#include "tools/tool_flags.h"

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

int Run() {
  if (FLAGS_imu.empty()) return FailFlag(kTool, "imu", FLAGS_imu, "required (one or more paths)");
  const std::vector<std::string> paths = SplitCommaList(FLAGS_imu);
  for (const std::string& path : paths) {
    if (path.empty()) return FailFlag(kTool, "imu", FLAGS_imu, "empty path in the list");
  }
  if (!IsSensorChoice(FLAGS_sensor)) {
    return FailFlag(kTool, "sensor", FLAGS_sensor, std::string("must be ") + kSensorChoices);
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
  std::fflush(stdout);
  return std::ferror(stdout) ? Fail(kTool, "cannot write to stdout") : 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(orientrack::kTool,
                             "calibrate_imu --imu=PATH[,PATH...] [--sensor=auto|ece276a|si|broad]",
                             "calibrate_imu", &argc, &argv);
  return orientrack::RunTool(orientrack::kTool, [] { return orientrack::Run(); });
}
