// uncertainty_bench: are the solve's own sigmas (SolverControls::compute_uncertainty,
// solve_trajectory --uncertainty) honest? For every shared recording with truth, solved with
// the preset's defaults (and, for comparison, with the gyro errors fitted per log at the group
// priors), the share of scored samples whose error is within 2 sigma:
//   inclination error against tilt_sigma, heading error (relative to the first scored sample;
//   the gauge fixes the first sample's heading) against heading_sigma.
// Then the covariance's cost: solve time without and with it, side by side, median of --repeats.
//
//   build/bin/uncertainty_bench [--datasets=ece,broad] [--repeats=3]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/shared_data.h"
#include "core/units.h"
#include "estimator/estimator.h"
#include "eval/metrics.h"
#include "tools/cli.h"
#include "tools/tool_flags.h"

DEFINE_string(datasets, "ece,broad", "Comma-separated: ece (ece276a recordings 1-9), broad.");
DEFINE_string(ece_recordings, "1,2,3,4,5,6,7,8,9", "ECE recordings with VICON.");
DEFINE_string(data_dir, ORIENTRACK_SHARED_DATA_DIR, "Shared data folder.");
DEFINE_int32(repeats, 3, "Speed: solves per setting on the longest recording (median).");
DEFINE_bool(per_log, true, "Also score the per-log gyro error fit (the group priors).");

namespace orientrack {
namespace {

constexpr char kTool[] = "uncertainty_bench";

struct Coverage {
  std::vector<double> tilt_z, heading_z;  // error / sigma per scored sample (sigma scale 1)
  double total_deg = 0.0;
  double heading_deg = 0.0;
  double final_heading_sigma_deg = 0.0;
  double max_heading_error_deg = 0.0;  // relative to the first scored sample
  double tilt_within = 0.0;            // share of samples within 2 sigma
  double heading_within = 0.0;
  size_t samples = 0;
};

double WrapDeg(double a) { return std::remainder(a, 360.0); }

// The sigma at time t: the sample at or before t.
double SigmaAt(const Trajectory& trajectory, const std::vector<double>& sigma, double t) {
  const auto it = std::upper_bound(trajectory.timestamp_s.begin(), trajectory.timestamp_s.end(), t);
  const size_t i = it == trajectory.timestamp_s.begin()
                       ? 0
                       : static_cast<size_t>(it - trajectory.timestamp_s.begin()) - 1;
  return sigma[std::min(i, sigma.size() - 1)];
}

bool Score(const BenchRecording& recording, const EstimatorOptions& options_in, Coverage* out,
           std::string* error) {
  EstimatorOptions options = options_in;
  options.solver.compute_uncertainty = true;
  options.model.tilt_sigma_scale = options.model.heading_sigma_scale = 1.0;
  EstimatorResult result;
  ErrorFigures figures;
  ErrorSeries series;
  if (!EstimateTrajectory(recording.imu, options, &result, error) ||
      !EvaluateTrajectory(result.trajectory, recording.truth, &figures, error, &series)) {
    *error = recording.name + ": " + *error;
    return false;
  }
  *out = Coverage();
  out->total_deg = figures.total_deg;
  out->heading_deg = figures.heading_deg;
  out->final_heading_sigma_deg = kRadToDeg * (result.heading_sigma_rad.back());
  size_t tilt_in = 0, heading_in = 0;
  const size_t n = series.timestamp_s.size();
  for (size_t i = 0; i < n; ++i) {
    const double t = series.timestamp_s[i];
    const double tilt_sigma = kRadToDeg * (SigmaAt(result.trajectory, result.tilt_sigma_rad, t));
    const double heading_sigma =
        kRadToDeg * (SigmaAt(result.trajectory, result.heading_sigma_rad, t));
    const double heading =
        std::abs(WrapDeg(series.heading_error_deg[i] - series.heading_error_deg[0]));
    out->max_heading_error_deg = std::max(out->max_heading_error_deg, heading);
    out->tilt_z.push_back(series.inclination_error_deg[i] / std::max(tilt_sigma, 1e-12));
    out->heading_z.push_back(heading / std::max(heading_sigma, 1e-12));
    tilt_in += series.inclination_error_deg[i] <= 2.0 * tilt_sigma;
    heading_in += heading <= 2.0 * heading_sigma;
  }
  out->samples = n;
  out->tilt_within = n ? static_cast<double>(tilt_in) / n : 0.0;
  out->heading_within = n ? static_cast<double>(heading_in) / n : 0.0;
  return true;
}

EstimatorOptions Preset(const BenchRecording& r) {
  return EstimatorOptions::ForSensor(r.calibration.sensor, r.calibration.static_period.found);
}

EstimatorOptions PerLog(const BenchRecording& r) {
  EstimatorOptions options = Preset(r);
  options.model.gyro_error_prior_mean.clear();
  options.model.gyro_error_prior_sigma.clear();
  return options;
}

double MedianSolveS(const BenchRecording& r, EstimatorOptions options, bool uncertainty,
                    std::string* error) {
  options.solver.compute_uncertainty = uncertainty;
  std::vector<double> times;
  for (int i = 0; i < FLAGS_repeats; ++i) {
    EstimatorResult result;
    if (!EstimateTrajectory(r.imu, options, &result, error)) return -1.0;
    times.push_back(result.solve_time_s);
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

// The scale s of a sigma that puts the share `target` of the pooled samples within 2 s sigma.
double ScaleFor(const std::vector<const std::vector<double>*>& z, double target) {
  std::vector<double> all;
  for (const auto* v : z) all.insert(all.end(), v->begin(), v->end());
  if (all.empty()) return 1.0;
  const size_t k = std::min(all.size() - 1, static_cast<size_t>(target * all.size()));
  std::nth_element(all.begin(), all.begin() + k, all.end());
  return all[k] / 2.0;
}

double Within(const std::vector<double>& z, double scale) {
  size_t in = 0;
  for (double v : z) in += v <= 2.0 * scale;
  return z.empty() ? 0.0 : static_cast<double>(in) / z.size();
}

// Sigma scales fitted by leave-one-recording-out for 95 % pooled 2-sigma coverage (per dataset
// the recordings are pooled across datasets here: one scale per sensor type is what the options
// carry, so run with one dataset at a time to fit a preset's).
void PrintCalibration(const char* setting, const std::vector<std::string>& names,
                      const std::vector<Coverage>& c) {
  const size_t n = c.size();
  if (n < 2) return;
  std::printf("\n-- %s: sigma scales for 95%% pooled 2-sigma coverage, fitted leave-one-out --\n",
              setting);
  std::printf("%-40s %10s %10s %9s %9s\n", "left out", "tilt_scale", "head_scale", "tilt_2s",
              "head_2s");
  double tilt_in = 0, head_in = 0, samples = 0, worst = 1.0;
  std::string worst_name;
  for (size_t h = 0; h < n; ++h) {
    std::vector<const std::vector<double>*> tz, hz;
    for (size_t o = 0; o < n; ++o) {
      if (o == h) continue;
      tz.push_back(&c[o].tilt_z);
      hz.push_back(&c[o].heading_z);
    }
    const double ts = ScaleFor(tz, 0.95), hs = ScaleFor(hz, 0.95);
    const double tw = Within(c[h].tilt_z, ts), hw = Within(c[h].heading_z, hs);
    std::printf("%-40.40s %10.3f %10.3f %8.1f%% %8.1f%%\n", names[h].c_str(), ts, hs, 100 * tw,
                100 * hw);
    tilt_in += tw * c[h].tilt_z.size();
    head_in += hw * c[h].heading_z.size();
    samples += c[h].tilt_z.size();
    if (std::min(tw, hw) < worst) {
      worst = std::min(tw, hw);
      worst_name = names[h];
    }
  }
  std::vector<const std::vector<double>*> tz, hz;
  for (const Coverage& x : c) {
    tz.push_back(&x.tilt_z);
    hz.push_back(&x.heading_z);
  }
  std::printf(
      "in-sample scales: tilt %.3f, heading %.3f; leave-one-out pooled coverage tilt "
      "%.1f%%, heading %.1f%%; worst %s %.1f%%\n",
      ScaleFor(tz, 0.95), ScaleFor(hz, 0.95), 100 * tilt_in / samples, 100 * head_in / samples,
      worst_name.c_str(), 100 * worst);
}

int Run() {
  std::string error;
  std::vector<BenchRecording> recordings;
  if (!LoadBenchRecordings(FLAGS_data_dir, FLAGS_datasets, FLAGS_ece_recordings, &recordings,
                           &error)) {
    return Fail(kTool, error);
  }
  struct Setting {
    const char* name;
    EstimatorOptions (*options)(const BenchRecording&);
  };
  std::vector<Setting> settings = {{"preset", &Preset}};
  if (FLAGS_per_log) settings.push_back({"per_log", &PerLog});
  for (const Setting& setting : settings) {
    std::printf("\n== %s: 2-sigma coverage (share of scored samples within 2 sigma) ==\n",
                setting.name);
    std::printf("%-40s %8s %8s %9s %10s %8s %8s\n", "recording", "total", "heading", "max_head",
                "final_sig", "tilt_2s", "head_2s");
    std::string dataset;
    std::vector<Coverage> coverages;
    std::vector<std::string> names;
    double tilt_sum = 0, heading_sum = 0;
    size_t samples = 0, below_half = 0;
    double worst = 1.0;
    std::string worst_name;
    auto flush = [&]() {
      if (samples == 0) return;
      std::printf(
          "%-40s %8s %8s %9s %10s %7.1f%% %7.1f%%   (pooled; worst %s %.1f%%, %zu "
          "below 50%%)\n",
          (dataset + " pooled").c_str(), "", "", "", "", 100 * tilt_sum / samples,
          100 * heading_sum / samples, worst_name.c_str(), 100 * worst, below_half);
      tilt_sum = heading_sum = 0;
      samples = below_half = 0;
      worst = 1.0;
    };
    for (const BenchRecording& r : recordings) {
      if (r.dataset != dataset) {
        flush();
        dataset = r.dataset;
      }
      Coverage c;
      if (!Score(r, setting.options(r), &c, &error)) return Fail(kTool, error);
      std::printf("%-40.40s %8.2f %8.2f %9.2f %10.2f %7.1f%% %7.1f%%\n", r.name.c_str(),
                  c.total_deg, c.heading_deg, c.max_heading_error_deg, c.final_heading_sigma_deg,
                  100 * c.tilt_within, 100 * c.heading_within);
      tilt_sum += c.tilt_within * c.samples;
      heading_sum += c.heading_within * c.samples;
      samples += c.samples;
      const double lower = std::min(c.tilt_within, c.heading_within);
      if (lower < worst) {
        worst = lower;
        worst_name = r.name;
      }
      below_half += lower < 0.5;
      std::fflush(stdout);
      coverages.push_back(c);
      names.push_back(r.name);
    }
    flush();
    PrintCalibration(setting.name, names, coverages);
    coverages.clear();
    names.clear();
  }
  const auto longest = std::max_element(
      recordings.begin(), recordings.end(),
      [](const BenchRecording& a, const BenchRecording& b) { return a.imu.size() < b.imu.size(); });
  if (longest == recordings.end()) return 0;
  EstimatorOptions unchecked = Preset(*longest);
  unchecked.model.gyro_error_check_mean.clear();
  const double plain = MedianSolveS(*longest, unchecked, false, &error);
  const double without = MedianSolveS(*longest, Preset(*longest), false, &error);
  const double with = MedianSolveS(*longest, Preset(*longest), true, &error);
  if (plain < 0 || without < 0 || with < 0) return Fail(kTool, longest->name + ": " + error);
  const double n = static_cast<double>(longest->imu.size());
  std::printf("\n== speed: %s, %zu samples, median of %d, side by side ==\n", longest->name.c_str(),
              longest->imu.size(), FLAGS_repeats);
  std::printf("solve, no gyro error check       %8.3f us/sample\n", 1e6 * plain / n);
  std::printf("solve (preset)                   %8.3f us/sample  (%.2fx)\n", 1e6 * without / n,
              without / plain);
  std::printf("solve (preset) + uncertainty     %8.3f us/sample  (%.2fx the preset's solve)\n",
              1e6 * with / n, with / without);
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags("uncertainty_bench",
                             "uncertainty_bench [--datasets=ece,broad] [--repeats=3]\n"
                             "2-sigma coverage of the solve's tilt and heading sigmas against "
                             "ground truth, and the covariance's cost.",
                             "/bench/", &argc, &argv);
  return orientrack::RunTool("uncertainty_bench", [] { return orientrack::Run(); });
}
