// loo_defaults: chooses among candidate estimator settings by leave-one-recording-out on the
// shared recordings with truth, and prints, next to the in-sample figure (the candidate best on
// all recordings, scored on those same recordings), the leave-one-out figure (for each recording,
// the candidate best on the others, scored on it) and the worst recording.
//
//   build/bin/loo_defaults [--datasets=ece,broad] [--candidates="name:field=value,...;..."]
//
// A candidate overrides fields of EstimatorOptions::ForSensor(sensor of the recording); fields
// it does not name keep that default. The key latency_s (seconds) replaces the sensor preset's
// SensorDescription::latency_s: the loaded timestamps are shifted by (preset - candidate), so
// that the IMU is read as lagging its truth by latency_s, e.g.
//   --datasets=ece --candidates="0ms:latency_s=0;10ms:latency_s=0.01;..." The selection criterion
//   is the mean total error (degrees
// RMSE, heading offset removed), as the README's tables report it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "bench/shared_data.h"
#include "core/calibration.h"
#include "estimator/estimator.h"
#include "eval/metrics.h"
#include "io/load.h"
#include "tools/cli.h"
#include "tools/tool_flags.h"

DEFINE_string(datasets, "ece,broad", "Comma-separated: ece (ece276a recordings 1-9), broad.");
DEFINE_string(ece_recordings, "1,2,3,4,5,6,7,8,9", "ECE recordings with VICON.");
DEFINE_string(data_dir, ORIENTRACK_SHARED_DATA_DIR, "Shared data folder.");
DEFINE_string(candidates,
              "off:gyro_scale_prior_sigma=0,gyro_misalignment_prior_sigma_rad=0,"
              "gyro_rotation_prior_sigma_rad=0;"
              "scale_0.003:gyro_scale_prior_sigma=0.003,gyro_misalignment_prior_sigma_rad=0,"
              "gyro_rotation_prior_sigma_rad=0;"
              "scale_0.01:gyro_scale_prior_sigma=0.01,gyro_misalignment_prior_sigma_rad=0,"
              "gyro_rotation_prior_sigma_rad=0;"
              "scale_misalign_0.003_0.02:gyro_scale_prior_sigma=0.003,"
              "gyro_misalignment_prior_sigma_rad=0.02,gyro_rotation_prior_sigma_rad=0;"
              "scale_misalign_0.05_0.05:gyro_scale_prior_sigma=0.05,"
              "gyro_misalignment_prior_sigma_rad=0.05,gyro_rotation_prior_sigma_rad=0;"
              "all_0.003_0.005_0.005:gyro_scale_prior_sigma=0.003,"
              "gyro_misalignment_prior_sigma_rad=0.005,gyro_rotation_prior_sigma_rad=0.005;"
              "all_0.003_0.02_0.02:gyro_scale_prior_sigma=0.003,"
              "gyro_misalignment_prior_sigma_rad=0.02,gyro_rotation_prior_sigma_rad=0.02;"
              "all_0.05_0.05_0.02:gyro_scale_prior_sigma=0.05,"
              "gyro_misalignment_prior_sigma_rad=0.05,gyro_rotation_prior_sigma_rad=0.02",
              "Semicolon-separated candidates, simplest first, each name:field=value,... (fields: "
              "kFields in bench/loo_defaults.cc, and latency_s, the sensor latency in s). The "
              "one-standard-error rule picks the first "
              "candidate within one standard error of the best mean.");
DEFINE_bool(per_recording, true, "Print the error of every candidate on every recording.");

namespace orientrack {
namespace {

constexpr char kTool[] = "loo_defaults";

// The model fields a candidate may set.
const std::map<std::string, double ModelOptions::*> kFields = {
    {"gyro_scale_prior_sigma", &ModelOptions::gyro_scale_prior_sigma},
    {"gyro_misalignment_prior_sigma_rad", &ModelOptions::gyro_misalignment_prior_sigma_rad},
    {"gyro_rotation_prior_sigma_rad", &ModelOptions::gyro_rotation_prior_sigma_rad},
    {"gyro_noise_rad_s_sqrt_hz", &ModelOptions::gyro_noise_rad_s_sqrt_hz},
    {"accel_noise_m_s2_sqrt_hz", &ModelOptions::accel_noise_m_s2_sqrt_hz},
    {"velocity_sigma_m_s", &ModelOptions::velocity_sigma_m_s},
    {"velocity_correlation_s", &ModelOptions::velocity_correlation_s},
    {"accel_magnitude_tolerance_g", &ModelOptions::accel_magnitude_tolerance_g},
    {"node_spacing_s", &ModelOptions::node_spacing_s},
    {"bias_knot_spacing_s", &ModelOptions::bias_knot_spacing_s},
    {"bias_prior_sigma_rad_s", &ModelOptions::bias_prior_sigma_rad_s},
    {"bias_random_walk_rad_s_sqrt_s", &ModelOptions::bias_random_walk_rad_s_sqrt_s},
    {"accel_bias_prior_sigma_g", &ModelOptions::accel_bias_prior_sigma_g},
    {"accel_scale_prior_sigma", &ModelOptions::accel_scale_prior_sigma},
};

// The pseudo-field of a candidate that sets the sensor latency instead of an option.
constexpr char kLatencyField[] = "latency_s";

struct Candidate {
  std::string name;
  std::vector<std::pair<double ModelOptions::*, double>> settings;
  bool sets_latency = false;
  double latency_s = 0.0;  // SensorDescription::latency_s to use, when sets_latency
};

std::vector<std::string> Split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  size_t begin = 0;
  while (begin <= text.size()) {
    const size_t end = std::min(text.find(separator, begin), text.size());
    if (end > begin) parts.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  return parts;
}

// False with *error naming the candidate and the problem.
bool ParseCandidates(const std::string& text, std::vector<Candidate>* candidates,
                     std::string* error) {
  for (const std::string& entry : Split(text, ';')) {
    const size_t colon = entry.find(':');
    Candidate candidate;
    candidate.name = entry.substr(0, colon);
    if (colon != std::string::npos) {
      for (const std::string& setting : Split(entry.substr(colon + 1), ',')) {
        const size_t equals = setting.find('=');
        const std::string field = setting.substr(0, equals);
        const auto found = kFields.find(field);
        if (equals == std::string::npos || (found == kFields.end() && field != kLatencyField)) {
          *error = "candidate '" + candidate.name + "': '" + setting +
                   "' is not field=value with a known field";
          return false;
        }
        char* end = nullptr;
        const std::string value = setting.substr(equals + 1);
        const double number = std::strtod(value.c_str(), &end);
        if (end == value.c_str() || *end != '\0') {
          *error = "candidate '" + candidate.name + "': '" + value + "' is not a number";
          return false;
        }
        if (field == kLatencyField) {
          candidate.sets_latency = true;
          candidate.latency_s = number;
        } else {
          candidate.settings.emplace_back(found->second, number);
        }
      }
    }
    candidates->push_back(candidate);
  }
  if (candidates->empty()) {
    *error = "no candidates";
    return false;
  }
  return true;
}

using Recording = BenchRecording;

bool LoadRecordings(std::vector<Recording>* recordings, std::string* error) {
  return LoadBenchRecordings(FLAGS_data_dir, FLAGS_datasets, FLAGS_ece_recordings, recordings,
                             error);
}

struct Score {
  double total_deg = 0.0;
  double inclination_deg = 0.0;
};

// The candidate with the lowest mean total error over `rows` (indices into errors[c]).
size_t BestCandidate(const std::vector<std::vector<Score>>& errors,
                     const std::vector<size_t>& rows) {
  size_t best = 0;
  double best_mean = std::numeric_limits<double>::infinity();
  for (size_t c = 0; c < errors.size(); ++c) {
    double sum = 0.0;
    for (size_t r : rows) sum += errors[c][r].total_deg;
    const double mean = sum / static_cast<double>(rows.size());
    if (mean < best_mean) {
      best_mean = mean;
      best = c;
    }
  }
  return best;
}

// The one-standard-error rule: the first (simplest) candidate whose mean total error over `rows`
// is within one standard error (of the best candidate's per-recording errors) of the best mean.
// Differences smaller than that are noise on this many recordings; the simpler model then has
// fewer parameters free to absorb what the model leaves out.
size_t OneSeCandidate(const std::vector<std::vector<Score>>& errors,
                      const std::vector<size_t>& rows) {
  const size_t best = BestCandidate(errors, rows);
  const double n = static_cast<double>(rows.size());
  double sum = 0.0, sum_sq = 0.0;
  for (size_t r : rows) {
    sum += errors[best][r].total_deg;
    sum_sq += errors[best][r].total_deg * errors[best][r].total_deg;
  }
  const double mean = sum / n;
  const double variance = n > 1 ? std::max(0.0, (sum_sq - n * mean * mean) / (n - 1)) : 0.0;
  const double standard_error = std::sqrt(variance / n);
  for (size_t c = 0; c < errors.size(); ++c) {
    double total = 0.0;
    for (size_t r : rows) total += errors[c][r].total_deg;
    if (total / n <= mean + standard_error) return c;
  }
  return best;
}

// The paired one-standard-error rule: the first (simplest) candidate whose per-recording excess
// over the best candidate has a mean within one standard error of that excess. Recordings differ
// from each other far more than candidates differ on one recording (ECE totals 1-10 deg), so the
// unpaired rule above keeps the simplest candidate even when another is better on every recording;
// pairing by recording measures only the difference between candidates.
size_t PairedOneSeCandidate(const std::vector<std::vector<Score>>& errors,
                            const std::vector<size_t>& rows) {
  return PairedOneSeChoice(errors.size(), rows,
                           [&](size_t c, size_t r) { return errors[c][r].total_deg; });
}

int Run() {
  std::string error;
  std::vector<Candidate> candidates;
  if (!ParseCandidates(FLAGS_candidates, &candidates, &error)) {
    return FailFlag(kTool, "candidates", FLAGS_candidates, error);
  }
  std::vector<Recording> recordings;
  if (!LoadRecordings(&recordings, &error)) return Fail(kTool, error);

  // errors[c][r]: candidate c on recording r.
  std::vector<std::vector<Score>> errors(candidates.size(), std::vector<Score>(recordings.size()));
  for (size_t r = 0; r < recordings.size(); ++r) {
    const Recording& recording = recordings[r];
    for (size_t c = 0; c < candidates.size(); ++c) {
      EstimatorOptions options = EstimatorOptions::ForSensor(
          recording.calibration.sensor, recording.calibration.static_period.found);
      for (const auto& [field, value] : candidates[c].settings) {
        options.model.*field = value;
        if (field == &ModelOptions::gyro_scale_prior_sigma ||
            field == &ModelOptions::gyro_misalignment_prior_sigma_rad ||
            field == &ModelOptions::gyro_rotation_prior_sigma_rad) {
          // A gyro prior: the per-log model in place of the preset's device calibration (as
          // MakeEstimatorOptions does for the flags).
          options.model.gyro_error_prior_mean.clear();
          options.model.gyro_error_prior_sigma.clear();
        }
      }
      if (!options.IsValid(&error)) return FailFlag(kTool, "candidates", candidates[c].name, error);
      ImuRecording shifted;
      const ImuRecording* imu = &recording.imu;
      if (candidates[c].sets_latency) {
        SensorDescription preset;
        if (!SensorPreset(recording.calibration.sensor, &preset)) {
          return Fail(kTool, recording.name + ": no preset '" + recording.calibration.sensor + "'");
        }
        shifted = recording.imu;
        for (double& t : shifted.timestamp_s) t += preset.latency_s - candidates[c].latency_s;
        imu = &shifted;
      }
      EstimatorResult result;
      ErrorFigures figures;
      if (!EstimateTrajectory(*imu, options, &result, &error) ||
          !EvaluateTrajectory(result.trajectory, recording.truth, &figures, &error)) {
        return Fail(kTool, recording.name + ": " + candidates[c].name + ": " + error);
      }
      errors[c][r] = {figures.total_deg, figures.inclination_deg};
    }
  }

  std::map<std::string, std::vector<size_t>> by_dataset;
  for (size_t r = 0; r < recordings.size(); ++r) by_dataset[recordings[r].dataset].push_back(r);
  for (const auto& [dataset, rows] : by_dataset) {
    std::printf("\n== %s: %zu recordings; total / inclination error, degrees RMSE ==\n",
                dataset.c_str(), rows.size());
    if (FLAGS_per_recording) {
      std::printf("%-46s", "recording");
      for (const Candidate& candidate : candidates) std::printf(" %14.14s", candidate.name.c_str());
      std::printf("\n");
      for (size_t r : rows) {
        std::printf("%-46.46s", recordings[r].name.c_str());
        for (size_t c = 0; c < candidates.size(); ++c) {
          std::printf("  %6.2f/%5.2f", errors[c][r].total_deg, errors[c][r].inclination_deg);
        }
        std::printf("\n");
      }
    }
    std::printf("%-34s %8s %8s  %s\n", "candidate", "total", "inclin", "worst recording (total)");
    for (size_t c = 0; c < candidates.size(); ++c) {
      double total = 0, inclination = 0;
      size_t worst = rows.front();
      for (size_t r : rows) {
        total += errors[c][r].total_deg;
        inclination += errors[c][r].inclination_deg;
        if (errors[c][r].total_deg > errors[c][worst].total_deg) worst = r;
      }
      const double n = static_cast<double>(rows.size());
      std::printf("%-34s %8.3f %8.3f  %s (%.2f)\n", candidates[c].name.c_str(), total / n,
                  inclination / n, recordings[worst].name.c_str(), errors[c][worst].total_deg);
    }
    std::printf("%-30s %-44s %8s %8s  %s\n", "rule / figure", "choice", "total", "inclin",
                "worst recording (total)");
    using Chooser = size_t (*)(const std::vector<std::vector<Score>>&, const std::vector<size_t>&);
    const std::pair<const char*, Chooser> rules[] = {{"best mean", &BestCandidate},
                                                     {"one-SE rule", &OneSeCandidate},
                                                     {"paired one-SE", &PairedOneSeCandidate}};
    for (const auto& [rule, choose] : rules) {
      // In sample: one candidate chosen on all recordings, scored on them.
      const size_t chosen = choose(errors, rows);
      double in_total = 0, in_inclination = 0;
      size_t in_worst = rows.front();
      for (size_t r : rows) {
        in_total += errors[chosen][r].total_deg;
        in_inclination += errors[chosen][r].inclination_deg;
        if (errors[chosen][r].total_deg > errors[chosen][in_worst].total_deg) in_worst = r;
      }
      // Leave one out: for each recording, the candidate chosen on the others, scored on it.
      double loo_total = 0, loo_inclination = 0, loo_worst_deg = -1.0;
      size_t loo_worst = rows.front();
      std::map<size_t, int> picks;
      for (size_t held_out : rows) {
        std::vector<size_t> others;
        for (size_t r : rows) {
          if (r != held_out) others.push_back(r);
        }
        const size_t c = others.empty() ? chosen : choose(errors, others);
        ++picks[c];
        loo_total += errors[c][held_out].total_deg;
        loo_inclination += errors[c][held_out].inclination_deg;
        if (errors[c][held_out].total_deg > loo_worst_deg) {
          loo_worst_deg = errors[c][held_out].total_deg;
          loo_worst = held_out;
        }
      }
      const double n = static_cast<double>(rows.size());
      std::printf("%-30s %-44s %8.3f %8.3f  %s (%.2f)\n",
                  (std::string(rule) + ", in-sample").c_str(), candidates[chosen].name.c_str(),
                  in_total / n, in_inclination / n, recordings[in_worst].name.c_str(),
                  errors[chosen][in_worst].total_deg);
      std::string picked;
      for (const auto& [c, count] : picks) {
        picked += (picked.empty() ? "" : ",") + candidates[c].name + "x" + std::to_string(count);
      }
      std::printf("%-30s %-44s %8.3f %8.3f  %s (%.2f)\n",
                  (std::string(rule) + ", leave-one-out").c_str(), picked.c_str(), loo_total / n,
                  loo_inclination / n, recordings[loo_worst].name.c_str(), loo_worst_deg);
    }
  }
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(
      "loo_defaults",
      "loo_defaults [--datasets=ece,broad] [--candidates=\"name:field=value,...;...\"]\n"
      "Leave-one-recording-out choice among candidate estimator settings.",
      "/bench/", &argc, &argv);
  return orientrack::RunTool("loo_defaults", [] { return orientrack::Run(); });
}
