// gyro_model_loo: which gyro error model should a log get? Leave-one-recording-out on the
// shared recordings with truth (one dataset at a time). For each recording, the device is
// calibrated on the other recordings of its dataset (CalibrateDevice, with the between-recording
// spread), and the recording is solved:
//   per_log   its own fit, the preset's group priors centred at zero (the former default);
//   gyro_off  no gyro error terms;
//   device    theta held at the device's (ApplyDeviceCalibration kFixed);
//   hier      the hierarchical prior: mean the device's, sigma its between-recording spread;
//   checked   per_log with the check (ModelOptions::gyro_error_check_mean = the device's):
//             the fit is rejected, theta held at the device's, when its deviation chi2 exceeds
//             the threshold; "tilt from fit": a rejected log's samples the device solve's
//             heading on the fit's tilt (detail::CombineTiltAndHeading, the default), "all
//             held": the device solve's samples, "entries held": only the deviating entries
//             held. The threshold is chosen among --thresholds by leave-one-out (for each
//             recording the best on the others; ties: the strictest, the check exists to guard
//             against the failure), and printed in-sample, leave-one-out and the worst.
// Every figure is total / inclination, degrees RMSE (eval/metrics).
//
//   build/bin/gyro_model_loo [--datasets=broad] [--thresholds=2,4,8,16,32,1e9]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "bench/shared_data.h"
#include "estimator/device_calibration.h"
#include "estimator/estimator.h"
#include "estimator/gyro_error_check.h"
#include "eval/metrics.h"
#include "tools/cli.h"
#include "tools/tool_flags.h"

DEFINE_string(datasets, "broad", "Comma-separated: ece (ece276a recordings 1-9), broad.");
DEFINE_string(ece_recordings, "1,2,3,4,5,6,7,8,9", "ECE recordings with VICON.");
DEFINE_string(data_dir, ORIENTRACK_SHARED_DATA_DIR, "Shared data folder.");
DEFINE_string(thresholds, "2,4,8,16,32,1e9",
              "Candidate chi2 thresholds of the check (1e9 = never).");

namespace orientrack {
namespace {

constexpr char kTool[] = "gyro_model_loo";

struct Score {
  double total = 0.0, inclination = 0.0;
};

EstimatorOptions PerLog(const BenchRecording& r) {
  EstimatorOptions options =
      EstimatorOptions::ForSensor(r.calibration.sensor, r.calibration.static_period.found);
  options.model.gyro_error_prior_mean.clear();
  options.model.gyro_error_prior_sigma.clear();
  options.model.gyro_error_check_mean.clear();
  options.model.gyro_error_check_chi2 = 0.0;
  return options;
}

bool Solve(const BenchRecording& r, const EstimatorOptions& options, Score* score,
           EstimatorResult* result, std::string* error) {
  ErrorFigures figures;
  if (!EstimateTrajectory(r.imu, options, result, error) ||
      !EvaluateTrajectory(result->trajectory, r.truth, &figures, error)) {
    *error = r.name + ": " + *error;
    return false;
  }
  *score = {figures.total_deg, figures.inclination_deg};
  return true;
}

int Run() {
  std::string error;
  std::vector<BenchRecording> recordings;
  if (!LoadBenchRecordings(FLAGS_data_dir, FLAGS_datasets, FLAGS_ece_recordings, &recordings,
                           &error)) {
    return Fail(kTool, error);
  }
  std::vector<double> thresholds;
  for (const std::string& t : SplitCommaList(FLAGS_thresholds)) {
    double value = 0.0;
    if (ParseDouble(t, &value) != NumberParse::kOk || !(value > 0)) {
      return FailFlag(kTool, "thresholds", FLAGS_thresholds, "must be numbers > 0");
    }
    thresholds.push_back(value);
  }
  std::sort(thresholds.begin(), thresholds.end());
  std::map<std::string, std::vector<size_t>> by_dataset;
  for (size_t r = 0; r < recordings.size(); ++r) by_dataset[recordings[r].dataset].push_back(r);

  for (const auto& [dataset, rows] : by_dataset) {
    const size_t n = rows.size();
    std::vector<Score> per_log(n), off(n), device(n), hier(n), tilt_from_fit(n);
    std::vector<double> chi2(n);
    std::vector<std::vector<Score>> partial(n);  // [recording][threshold]
    std::printf("\n== %s: %zu recordings, device calibrated on the others ==\n", dataset.c_str(),
                n);
    std::printf("%-40s %12s %12s %12s %12s %9s %12s\n", "recording", "per_log", "gyro_off",
                "device", "hier", "chi2", "dev+fit_tilt");
    for (size_t i = 0; i < n; ++i) {
      const BenchRecording& r = recordings[rows[i]];
      std::vector<DeviceRecording> others;
      for (size_t o : rows) {
        if (o != rows[i])
          others.push_back({recordings[o].path, &recordings[o].imu, PerLog(recordings[o])});
      }
      DeviceCalibration fold;
      if (!CalibrateDevice(others, r.calibration.sensor, DeviceCalibrationOptions(), &fold, nullptr,
                           &error)) {
        return Fail(kTool, error);
      }
      EstimatorOptions checked = PerLog(r), none = PerLog(r), held = PerLog(r), h = PerLog(r);
      none.model.gyro_scale_prior_sigma = none.model.gyro_misalignment_prior_sigma_rad =
          none.model.gyro_rotation_prior_sigma_rad = 0.0;
      ApplyDeviceCalibration(fold, DeviceCalibrationMode::kFixed, &held);
      ApplyDeviceCalibration(fold, DeviceCalibrationMode::kHierarchical, &h);
      checked.model.gyro_error_check_mean.assign(9, 0.0);
      for (int k = 0; k < 9; ++k) {
        if (fold.gyro_error_estimated[k])
          checked.model.gyro_error_check_mean[k] = fold.gyro_error_theta[k];
      }
      checked.model.gyro_error_check_chi2 = 1e300;  // computes the statistic, never rejects
      EstimatorResult result;
      Score ignored;
      if (!Solve(r, checked, &per_log[i], &result, &error)) return Fail(kTool, error);
      const Trajectory fitted = result.trajectory;
      if (!Solve(r, held, &device[i], &result, &error)) return Fail(kTool, error);
      // What the check gives a rejected log by default: the device solve's heading on the fit's
      // tilt.
      Trajectory combined;
      ErrorFigures figures;
      if (!detail::CombineTiltAndHeading(fitted, result.trajectory, &combined, &error) ||
          !EvaluateTrajectory(combined, r.truth, &figures, &error)) {
        return Fail(kTool, r.name + ": " + error);
      }
      tilt_from_fit[i] = {figures.total_deg, figures.inclination_deg};
      if (!Solve(r, none, &off[i], &result, &error) || !Solve(r, h, &hier[i], &result, &error) ||
          !Solve(r, checked, &ignored, &result, &error)) {
        return Fail(kTool, error);
      }
      chi2[i] = result.gyro_error_model.deviation_chi2;
      // Held in part: at each threshold the check rejects, the entries it holds.
      partial[i].resize(thresholds.size());
      for (size_t t = 0; t < thresholds.size(); ++t) {
        if (!(chi2[i] > thresholds[t])) {
          partial[i][t] = per_log[i];
          continue;
        }
        EstimatorOptions part = checked;
        part.model.gyro_error_check_chi2 = thresholds[t];
        part.model.gyro_error_check_hold_all = false;
        if (!Solve(r, part, &partial[i][t], &result, &error)) return Fail(kTool, error);
      }
      std::printf("%-40.40s %6.2f/%5.2f %6.2f/%5.2f %6.2f/%5.2f %6.2f/%5.2f %9.2f %6.2f/%5.2f\n",
                  r.name.c_str(), per_log[i].total, per_log[i].inclination, off[i].total,
                  off[i].inclination, device[i].total, device[i].inclination, hier[i].total,
                  hier[i].inclination, chi2[i], tilt_from_fit[i].total,
                  tilt_from_fit[i].inclination);
      std::fflush(stdout);
    }
    // The checked model at threshold index t: the log's fit unless its chi2 is above it, then
    // (mode) the entries the check picks held, every entry held at the device's, or that with the
    // fit's tilt (the default).
    enum Mode { kEntriesHeld = 0, kAllHeld = 1, kTiltFromFit = 2, kModes = 3 };
    const char* const mode_names[kModes] = {"entries held", "all held", "tilt from fit"};
    auto checked_score = [&](int mode, size_t i, size_t t) {
      if (mode == kEntriesHeld) return partial[i][t];
      if (!(chi2[i] > thresholds[t])) return per_log[i];
      return mode == kAllHeld ? device[i] : tilt_from_fit[i];
    };
    auto mean_over = [&](int mode, size_t t, size_t left_out) {
      double sum = 0.0;
      size_t count = 0;
      for (size_t i = 0; i < n; ++i) {
        if (i == left_out) continue;
        sum += checked_score(mode, i, t).total;
        ++count;
      }
      return sum / static_cast<double>(count);
    };
    auto best_threshold = [&](int mode, size_t left_out) {
      size_t best = 0;
      double best_mean = mean_over(mode, 0, left_out);
      for (size_t t = 1; t < thresholds.size(); ++t) {  // ascending: a tie keeps the stricter
        const double m = mean_over(mode, t, left_out);
        if (m < best_mean - 1e-12) {
          best = t;
          best_mean = m;
        }
      }
      return best;
    };
    std::printf("\n%-24s", "threshold");
    for (double t : thresholds) std::printf(" %9g", t);
    for (int mode = kModes - 1; mode >= 0; --mode) {
      std::printf("\nchecked, %-15s", mode_names[mode]);
      for (size_t t = 0; t < thresholds.size(); ++t) std::printf(" %9.3f", mean_over(mode, t, n));
    }
    std::printf("\n");
    struct Checked {
      size_t in_sample_threshold = 0;
      std::vector<Score> loo, in_sample;
    } checked_models[kModes];
    for (int mode = 0; mode < kModes; ++mode) {
      Checked& c = checked_models[mode];
      c.in_sample_threshold = best_threshold(mode, n);
      c.loo.resize(n);
      c.in_sample.resize(n);
      for (size_t i = 0; i < n; ++i) {
        const size_t t = best_threshold(mode, i);
        c.loo[i] = checked_score(mode, i, t);
        c.in_sample[i] = checked_score(mode, i, c.in_sample_threshold);
        std::printf("  %-13s left out %-40.40s threshold %g -> %s\n", mode_names[mode],
                    recordings[rows[i]].name.c_str(), thresholds[t],
                    chi2[i] > thresholds[t] ? "held" : "own fit");
      }
    }
    auto summary = [&](const char* name, const std::vector<Score>& s) {
      double total = 0, inclination = 0;
      size_t worst = 0, worst_vs_off = 0;
      for (size_t i = 0; i < n; ++i) {
        total += s[i].total;
        inclination += s[i].inclination;
        if (s[i].total > s[worst].total) worst = i;
        if (s[i].total - off[i].total > s[worst_vs_off].total - off[worst_vs_off].total)
          worst_vs_off = i;
      }
      std::printf("%-36s %8.3f %8.3f  worst %s (%.2f); most above gyro_off: %s (%+.2f)\n", name,
                  total / n, inclination / n, recordings[rows[worst]].name.c_str(), s[worst].total,
                  recordings[rows[worst_vs_off]].name.c_str(),
                  s[worst_vs_off].total - off[worst_vs_off].total);
    };
    std::printf("\n%-36s %8s %8s\n", "model", "total", "inclin");
    summary("per_log", per_log);
    summary("gyro_off", off);
    summary("device (LOO)", device);
    summary("hier (LOO)", hier);
    for (int mode = kModes - 1; mode >= 0; --mode) {
      const Checked& c = checked_models[mode];
      char name[64];
      std::snprintf(name, sizeof(name), "checked %s, in-sample (%g)", mode_names[mode],
                    thresholds[c.in_sample_threshold]);
      summary(name, c.in_sample);
      std::snprintf(name, sizeof(name), "checked %s, LOO", mode_names[mode]);
      summary(name, c.loo);
    }
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags("gyro_model_loo",
                             "gyro_model_loo [--datasets=broad] [--thresholds=2,4,8,16,32,1e9]\n"
                             "Leave-one-recording-out: per-log, device, hierarchical and checked "
                             "gyro error models.",
                             "/bench/", &argc, &argv);
  return orientrack::RunTool("gyro_model_loo", [] { return orientrack::Run(); });
}
