#include "tools/online_solve.h"

#include <cstdio>
#include <iostream>
#include <string>

#include "core/atomic_file.h"
#include "core/calibration.h"
#include "estimator/solve_summary.h"
#include "io/json.h"
#include "io/load.h"
#include "tools/cli.h"
#include "tools/interrupt.h"

namespace orientrack {
namespace {

// Rows leave standard output at least this often, in data time [s].
constexpr double kFlushIntervalS = 0.1;

// A file's checks of its SI data (core/calibration.h's CheckSiSamples: the median interval,
// the median |accel|, the sensors' ranges) on a stream's first kSamples samples: timestamps in
// ms, accel in g or counts. Each later sample's ranges the estimator checks (OnlineEstimator::Add).
class StreamUnitCheck {
 public:
  static constexpr size_t kSamples = 64;

  bool Add(double t_s, const Eigen::Vector3d& gyro_rad_s, const Eigen::Vector3d& accel_g,
           std::string* error) {
    if (first_.size() >= kSamples) return true;
    first_.timestamp_s.push_back(t_s);
    first_.gyro_rad_s.push_back(gyro_rad_s);
    first_.accel_g.push_back(accel_g);
    return first_.size() < kSamples || Check(error);
  }
  // End of the stream: the first samples' checks if not yet run (at least two samples).
  bool Finish(std::string* error) { return first_.size() == kSamples || Check(error); }

 private:
  bool Check(std::string* error) {
    first_.source = "standard input (its first " + std::to_string(first_.size()) + " samples)";
    return CheckSiSamples(first_, "column 't'", error);
  }
  ImuRecording first_;
};

// Where the rows go: standard output as they come (header first, flushed every
// kFlushIntervalS of data), or a file written once at the end (temporary file, then rename).
class RowSink {
 public:
  RowSink(const std::string& path, TrajectoryCsvFormat format)
      : path_(path), format_(format), to_stdout_(path == "-") {}

  bool Write(Trajectory* rows, std::string* error) {
    if (rows->size() == 0) return true;
    if (!to_stdout_) {
      all_.timestamp_s.insert(all_.timestamp_s.end(), rows->timestamp_s.begin(),
                              rows->timestamp_s.end());
      all_.q_world_body.insert(all_.q_world_body.end(), rows->q_world_body.begin(),
                               rows->q_world_body.end());
    } else {
      std::string text = TrajectoryCsvText(*rows, format_);
      if (header_written_) text.erase(0, text.find('\n') + 1);
      header_written_ = true;
      if (std::fwrite(text.data(), 1, text.size(), stdout) != text.size()) {
        *error = "standard output: write failed";
        return false;
      }
      if (rows->timestamp_s.back() - flushed_t_s_ >= kFlushIntervalS) {
        std::fflush(stdout);
        flushed_t_s_ = rows->timestamp_s.back();
      }
    }
    rows->timestamp_s.clear();
    rows->q_world_body.clear();
    return true;
  }

  bool Close(std::string* error) {
    if (!to_stdout_) return WriteTrajectoryCsv(path_, all_, format_, error);
    if (!header_written_) {
      const std::string header = TrajectoryCsvText(Trajectory(), format_);
      std::fwrite(header.data(), 1, header.size(), stdout);
    }
    if (std::fflush(stdout) != 0) {
      *error = "standard output: write failed";
      return false;
    }
    return true;
  }

 private:
  std::string path_;
  TrajectoryCsvFormat format_;
  bool to_stdout_;
  bool header_written_ = false;
  double flushed_t_s_ = -1e300;
  Trajectory all_;
};

}  // namespace

int RunOnlineSolve(const char* tool, const OnlineSolveInputs& inputs,
                   const OptionsForSensor& options_for_sensor) {
  const bool from_stdin = inputs.imu_path == "-";
  std::string error;
  ImuRecording imu;
  CalibrationReport calibration;
  double latency_s = 0.0;
  if (from_stdin) {
    // A stream has no whole log to find a rest in: the CSV's SI values as they come, the bias
    // left to the estimator with the no-rest prior (and the rests it finds as they come).
    calibration.sensor = inputs.sensor == "auto" ? "si" : inputs.sensor;
    SensorDescription sensor;
    if ((calibration.sensor != "si" && calibration.sensor != "broad") ||
        !SensorPreset(calibration.sensor, &sensor)) {
      return FailFlag(tool, "sensor", inputs.sensor,
                      "with --imu=- must be auto, si or broad (standard input is the IMU CSV "
                      "layout t,gx,gy,gz,ax,ay,az in SI units)");
    }
    latency_s = sensor.latency_s;
  } else if (!LoadImu(inputs.imu_path, inputs.sensor, StaticDetectorOptions(), &imu,
                      &calibration, &error)) {
    return Fail(tool, error);
  }
  const bool rest_found = !from_stdin && calibration.static_period.found;
  EstimatorOptions options;
  if (!options_for_sensor(calibration.sensor, rest_found, &options, &error)) {
    std::fprintf(stderr, "%s: error: %s (sensor %s, %s)\n", tool, error.c_str(),
                 calibration.sensor.c_str(), inputs.imu_path.c_str());
    return kExitBadFlags;
  }
  if (!inputs.quiet && !from_stdin) {
    std::fprintf(stderr, "%s: %s: %zu samples over %.1f s, sensor %s; online, lag %.3g s\n", tool,
                 inputs.imu_path.c_str(), imu.size(),
                 imu.timestamp_s.back() - imu.timestamp_s.front(), calibration.sensor.c_str(),
                 inputs.online.lag_s);
  }
  OnlineOptions online = inputs.online;
  if (online.window_s == 0.0) online.window_s = OnlineOptions::ForSensor(calibration.sensor).window_s;
  OnlineEstimator estimator(options, online);
  RowSink sink(inputs.out_path, inputs.format);
  Trajectory rows;
  auto fail = [&](const std::string& message) {
    std::string ignored;
    sink.Write(&rows, &ignored);  // what became final before the error stays written
    if (inputs.out_path == "-") std::fflush(stdout);
    return Fail(tool, message);
  };
  if (from_stdin) {
    ImuCsvLineReader reader("standard input");
    StreamUnitCheck units;
    std::string line;
    while (std::getline(std::cin, line)) {
      if (InterruptRequested()) return FailInterrupted(tool);
      bool sample = false;
      double t_s = 0.0;
      Eigen::Vector3d gyro, accel;
      if (!reader.Read(line, &sample, &t_s, &gyro, &accel, &error)) return fail(error);
      if (!sample) continue;
      if (!units.Add(t_s, gyro, accel, &error)) return fail(error);
      if (!estimator.Add(t_s - latency_s, gyro, accel, &rows, &error)) {
        return fail("standard input:" + std::to_string(reader.line_number()) + ": " + error);
      }
      if (!sink.Write(&rows, &error)) return Fail(tool, error);
    }
    if (!reader.Finish(&error)) return fail(error);
    if (!units.Finish(&error)) return fail(error);
  } else {
    for (size_t i = 0; i < imu.size(); ++i) {
      if (!estimator.Add(imu.timestamp_s[i], imu.gyro_rad_s[i], imu.accel_g[i], &rows, &error)) {
        return fail(inputs.imu_path + ": " + error);
      }
      if (InterruptRequested()) return FailInterrupted(tool);
      if (!sink.Write(&rows, &error)) return Fail(tool, error);
    }
  }
  if (!estimator.Finish(&rows, &error)) return fail(inputs.imu_path + ": " + error);
  if (!sink.Write(&rows, &error) || !sink.Close(&error)) return Fail(tool, error);

  const OnlineStats& stats = estimator.stats();
  const double p50_ms = estimator.UpdatePercentileMs(50);
  const double p99_ms = estimator.UpdatePercentileMs(99);
  if (!inputs.summary_path.empty()) {
    SolveSummary summary;
    summary.imu = from_stdin ? "-" : imu.source;
    summary.sensor = calibration.sensor;
    summary.backend = BackendName(options.solver.backend);
    summary.cost_model = CostModelName(options.model.cost_model);
    summary.samples = stats.samples;
    summary.nodes = stats.nodes;
    summary.iterations = static_cast<int>(stats.updates) * online.max_iterations;
    summary.converged = true;
    summary.termination = "online: end of input";
    summary.solve_time_s = stats.solve_time_s;
    summary.gyro_zero_rate_level_rad_s = calibration.gyro_zero_rate_level_rad_s;
    summary.bias_knot_spacing_s = options.model.bias_knot_spacing_s;
    summary.gyro_error_matrix = estimator.GyroErrorMatrix();
    summary.static_period_s = calibration.static_period.duration_s;
    summary.rest_periods = stats.rests;
    summary.gyro_dropouts = stats.gyro_dropouts;
    summary.duplicates_dropped = calibration.duplicates_dropped + stats.duplicates_dropped;
    summary.gaps = calibration.gaps;
    summary.gyro_error_model.model = summary.gyro_error_matrix.isZero(0.0) ? "none" : "fixed";
    summary.gyro_error_model.reason =
        "online: held at the preset's device calibration (a per-log fit needs the whole log)";
    nlohmann::ordered_json json = ToJson(summary);
    json["online_lag_s"] = inputs.online.lag_s;
    json["online_window_s"] = online.window_s;
    json["online_updates"] = stats.updates;
    json["online_update_p50_ms"] = p50_ms;
    json["online_update_p99_ms"] = p99_ms;
    if (!WriteFileAtomically(inputs.summary_path, JsonToText(json, /*one_line=*/false) + "\n",
                             &error)) {
      return Fail(tool, error);
    }
  }
  if (!inputs.quiet) {
    std::fprintf(stderr,
                 "%s: online: %zu samples, %zu window updates (p50 %.3f ms, p99 %.3f ms), "
                 "%.2f us/sample, wrote %s\n",
                 tool, stats.samples, stats.updates, p50_ms, p99_ms,
                 stats.samples > 0 ? 1e6 * stats.solve_time_s / static_cast<double>(stats.samples)
                                   : 0.0,
                 inputs.out_path == "-" ? "standard output" : inputs.out_path.c_str());
  }
  return 0;
}

}  // namespace orientrack
