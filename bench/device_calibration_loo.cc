// device_calibration_loo: does a device calibration (CalibrateDevice, estimator/device_calibration.h)
// generalise better than the preset's per-log gyro error estimation? Leave-one-recording-out on
// the shared recordings with truth: for each recording, the device is calibrated on the other
// recordings of its dataset, and the recording is solved with that calibration (fixed, and as a
// prior) and scored (eval/metrics EvaluateTrajectory, degrees RMSE). Printed next to the current
// default (EstimatorOptions::ForSensor: per-log gyro errors with the preset's priors), the gyro
// errors off, the preset as it is, and the in-sample figure (calibrated on all recordings, the scored one included).
// Then the speed: us/sample on the longest BROAD trial, per-log default against the calibration
// fixed (the 9 global gyro parameters out of the problem), side by side, median of --repeats.
//
//   build/bin/device_calibration_loo [--datasets=ece,broad] [--rotation_sigma_rad=0.02]
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "bench/shared_data.h"
#include "core/calibration.h"
#include "estimator/device_calibration.h"
#include "estimator/estimator.h"
#include "eval/metrics.h"
#include "io/load.h"
#include "tools/cli.h"
#include "tools/tool_flags.h"

DEFINE_string(datasets, "ece,broad", "Comma-separated: ece (ece276a recordings 1-9), broad.");
DEFINE_string(ece_recordings, "1,2,3,4,5,6,7,8,9", "ECE recordings with VICON.");
DEFINE_string(data_dir, ORIENTRACK_SHARED_DATA_DIR, "Shared data folder.");
DEFINE_double(rotation_sigma_rad, 0.02,
              "Also calibrate with the gyro-accel rotation estimated at this prior sigma "
              "(0 = skip that variant).");
DEFINE_int32(repeats, 5, "Speed: solves per setting on the longest BROAD trial (median).");
DEFINE_bool(per_recording, true, "Print every recording's figures.");

namespace orientrack {
namespace {

constexpr char kTool[] = "device_calibration_loo";

using Recording = BenchRecording;

bool LoadRecordings(std::vector<Recording>* recordings, std::string* error) {
  return LoadBenchRecordings(FLAGS_data_dir, FLAGS_datasets, FLAGS_ece_recordings, recordings,
                             error);
}

EstimatorOptions PresetOptions(const Recording& recording) {
  return EstimatorOptions::ForSensor(recording.calibration.sensor,
                                     recording.calibration.static_period.found);
}

// The preset without a device calibration it carries: the gyro errors fitted per log with the
// preset's priors (the default before presets carried calibrations).
EstimatorOptions PerLogOptions(const Recording& recording) {
  EstimatorOptions options = PresetOptions(recording);
  options.model.gyro_error_prior_mean.clear();
  options.model.gyro_error_prior_sigma.clear();
  return options;
}

struct Score {
  double total_deg = 0.0;
  double inclination_deg = 0.0;
};

bool Solve(const Recording& recording, const EstimatorOptions& options, Score* score,
           std::string* error) {
  EstimatorResult result;
  ErrorFigures figures;
  if (!EstimateTrajectory(recording.imu, options, &result, error) ||
      !EvaluateTrajectory(result.trajectory, recording.truth, &figures, error)) {
    *error = recording.name + ": " + *error;
    return false;
  }
  *score = {figures.total_deg, figures.inclination_deg};
  return true;
}

// The device calibrated on `rows` (indices into recordings); rotation_sigma_rad < 0 = preset's.
bool Calibrate(const std::vector<Recording>& recordings, const std::vector<size_t>& rows,
               double rotation_sigma_rad, DeviceCalibration* calibration, std::string* error) {
  std::vector<DeviceRecording> device;
  for (size_t r : rows) {
    EstimatorOptions options = PresetOptions(recordings[r]);
    if (rotation_sigma_rad >= 0) options.model.gyro_rotation_prior_sigma_rad = rotation_sigma_rad;
    device.push_back({recordings[r].path, &recordings[r].imu, options});
  }
  return CalibrateDevice(device, recordings[rows.front()].calibration.sensor,
                         DeviceCalibrationOptions(), calibration, nullptr, error);
}

void PrintTheta(const char* what, const DeviceCalibration& c) {
  const Eigen::Matrix<double, 9, 1> sigma = c.GyroErrorSigma();
  std::printf("%s theta (sigma), entries estimated and observed:", what);
  for (int k = 0; k < 9; ++k) {
    if (c.gyro_error_estimated[k]) {
      std::printf("  %d: %.5f (%.5f, spread %.5f)", k, c.gyro_error_theta[k], sigma[k],
                  c.gyro_error_spread[k]);
    }
  }
  std::printf("\n");
}

double SolveUsPerSample(const Recording& recording, const EstimatorOptions& options, int repeats,
                        int* iterations, std::string* error) {
  std::vector<double> us;
  for (int i = 0; i < repeats; ++i) {
    EstimatorResult result;
    if (!EstimateTrajectory(recording.imu, options, &result, error)) return -1.0;
    us.push_back(1e6 * result.solve_time_s / static_cast<double>(recording.imu.size()));
    *iterations = result.iterations;
  }
  std::sort(us.begin(), us.end());
  return us[us.size() / 2];
}

int Run() {
  std::string error;
  std::vector<Recording> recordings;
  if (!LoadRecordings(&recordings, &error)) return Fail(kTool, error);
  std::map<std::string, std::vector<size_t>> by_dataset;
  for (size_t r = 0; r < recordings.size(); ++r) by_dataset[recordings[r].dataset].push_back(r);

  for (const auto& [dataset, rows] : by_dataset) {
    // Columns: settings scored on every recording of the dataset.
    // preset: EstimatorOptions::ForSensor as it is (for ece276a its carried calibration, fitted
    // on these recordings: an in-sample figure).
    std::vector<std::string> names = {"per_log", "gyro_off", "preset"};
    std::vector<std::vector<Score>> scores(3, std::vector<Score>(recordings.size()));
    for (size_t r : rows) {
      EstimatorOptions off = PerLogOptions(recordings[r]);
      off.model.gyro_scale_prior_sigma = off.model.gyro_misalignment_prior_sigma_rad =
          off.model.gyro_rotation_prior_sigma_rad = 0.0;
      if (!Solve(recordings[r], PerLogOptions(recordings[r]), &scores[0][r], &error) ||
          !Solve(recordings[r], off, &scores[1][r], &error) ||
          !Solve(recordings[r], PresetOptions(recordings[r]), &scores[2][r], &error)) {
        return Fail(kTool, error);
      }
    }
    std::vector<double> variants = {-1.0};
    if (FLAGS_rotation_sigma_rad > 0) variants.push_back(FLAGS_rotation_sigma_rad);
    for (const double rotation : variants) {
      const std::string suffix = rotation < 0 ? "" : "+rot";
      DeviceCalibration all;
      if (!Calibrate(recordings, rows, rotation, &all, &error)) return Fail(kTool, error);
      PrintTheta((dataset + " device" + suffix + " (all recordings)").c_str(), all);
      const size_t in_sample = scores.size();
      names.push_back("dev" + suffix + "_in");
      names.push_back("dev" + suffix + "_loo");
      names.push_back("dev" + suffix + "_loo_prior");
      names.push_back("dev" + suffix + "_loo_hier");
      names.push_back("dev" + suffix + "_in_hier");
      scores.resize(scores.size() + 5, std::vector<Score>(recordings.size()));
      for (size_t held_out : rows) {
        EstimatorOptions options = PresetOptions(recordings[held_out]);
        ApplyDeviceCalibration(all, DeviceCalibrationMode::kFixed, &options);
        EstimatorOptions hier_options = PresetOptions(recordings[held_out]);
        ApplyDeviceCalibration(all, DeviceCalibrationMode::kHierarchical, &hier_options);
        if (!Solve(recordings[held_out], options, &scores[in_sample][held_out], &error) ||
            !Solve(recordings[held_out], hier_options, &scores[in_sample + 4][held_out], &error)) {
          return Fail(kTool, error);
        }
        std::vector<size_t> others;
        for (size_t r : rows) {
          if (r != held_out) others.push_back(r);
        }
        DeviceCalibration fold;
        if (!Calibrate(recordings, others, rotation, &fold, &error)) return Fail(kTool, error);
        for (const DeviceCalibrationMode mode :
             {DeviceCalibrationMode::kFixed, DeviceCalibrationMode::kPrior,
              DeviceCalibrationMode::kHierarchical}) {
          EstimatorOptions fold_options = PresetOptions(recordings[held_out]);
          ApplyDeviceCalibration(fold, mode, &fold_options);
          const size_t column = in_sample + 1 + static_cast<size_t>(mode);
          if (!Solve(recordings[held_out], fold_options, &scores[column][held_out], &error)) {
            return Fail(kTool, error);
          }
        }
      }
    }
    std::printf("\n== %s: %zu recordings; total / inclination error, degrees RMSE ==\n",
                dataset.c_str(), rows.size());
    if (FLAGS_per_recording) {
      std::printf("%-44s", "recording");
      for (const std::string& name : names) std::printf(" %15.15s", name.c_str());
      std::printf("\n");
      for (size_t r : rows) {
        std::printf("%-44.44s", recordings[r].name.c_str());
        for (size_t c = 0; c < names.size(); ++c) {
          std::printf("  %7.2f/%5.2f", scores[c][r].total_deg, scores[c][r].inclination_deg);
        }
        std::printf("\n");
      }
    }
    std::printf("%-20s %8s %8s  %s\n", "setting", "total", "inclin", "worst recording (total)");
    for (size_t c = 0; c < names.size(); ++c) {
      double total = 0, inclination = 0;
      size_t worst = rows.front();
      for (size_t r : rows) {
        total += scores[c][r].total_deg;
        inclination += scores[c][r].inclination_deg;
        if (scores[c][r].total_deg > scores[c][worst].total_deg) worst = r;
      }
      const double n = static_cast<double>(rows.size());
      std::printf("%-20s %8.3f %8.3f  %s (%.2f)\n", names[c].c_str(), total / n, inclination / n,
                  recordings[worst].name.c_str(), scores[c][worst].total_deg);
    }
    std::fflush(stdout);
  }

  // Speed on the longest BROAD trial: the calibration fixed takes theta out of the problem.
  const auto longest = std::max_element(
      recordings.begin(), recordings.end(), [](const Recording& a, const Recording& b) {
        return (a.dataset == "broad" ? a.imu.size() : 0) < (b.dataset == "broad" ? b.imu.size() : 0);
      });
  if (longest == recordings.end() || longest->dataset != "broad") return 0;
  std::vector<size_t> others;
  for (size_t r = 0; r < recordings.size(); ++r) {
    if (recordings[r].dataset == "broad" && &recordings[r] != &*longest) others.push_back(r);
  }
  DeviceCalibration fold;
  if (!Calibrate(recordings, others, -1.0, &fold, &error)) return Fail(kTool, error);
  const EstimatorOptions per_log = PerLogOptions(*longest);
  EstimatorOptions fixed = per_log;
  ApplyDeviceCalibration(fold, DeviceCalibrationMode::kFixed, &fixed);
  int per_log_iterations = 0, fixed_iterations = 0;
  // Interleaved runs are not needed: both settings run back to back, same machine, same load.
  const double per_log_us =
      SolveUsPerSample(*longest, per_log, FLAGS_repeats, &per_log_iterations, &error);
  const double fixed_us = SolveUsPerSample(*longest, fixed, FLAGS_repeats, &fixed_iterations, &error);
  if (per_log_us < 0 || fixed_us < 0) return Fail(kTool, longest->name + ": " + error);
  std::printf("\n== speed: %s, %zu samples, median of %d solves ==\n", longest->name.c_str(),
              longest->imu.size(), FLAGS_repeats);
  std::printf("%-40s %10.3f us/sample  %d iterations\n", "per-log gyro errors (default)", per_log_us,
              per_log_iterations);
  std::printf("%-40s %10.3f us/sample  %d iterations\n", "device calibration fixed", fixed_us,
              fixed_iterations);
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(
      "device_calibration_loo",
      "device_calibration_loo [--datasets=ece,broad] [--rotation_sigma_rad=0.02]\n"
      "Leave-one-recording-out: device calibration against per-log gyro error estimation.",
      "/bench/", &argc, &argv);
  return orientrack::RunTool("device_calibration_loo", [] { return orientrack::Run(); });
}
