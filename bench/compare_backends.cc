// compare_backends: back-end x recording table on the real recordings with ground truth —
// iterations, final cost, solve time, and the four error figures — plus per-dataset means.
//
//   build/bin/compare_backends [--backends=ceres_lm,gyro] [--datasets=ece,broad]
//                              [--ece_recordings=1,2,...] [any estimator flag, e.g. --node_spacing_s=0.1]
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "bench/shared_data.h"
#include "estimator/estimator.h"
#include "eval/metrics.h"
#include "io/load.h"
#include "tools/estimator_flags.h"
#include "tools/tool_flags.h"

DEFINE_string(backends, "ceres_lm,ceres_dogleg,pgd,gyro", "Comma-separated back-ends.");
DEFINE_string(datasets, "ece,broad", "Comma-separated: ece (ece276a recordings), broad.");
DEFINE_string(ece_recordings, "1,2,3,4,5,6,7,8,9", "ECE recordings with VICON.");
DEFINE_string(broad_trials, "", "Comma-separated BROAD trial files (default: every .mat in broad/).");
DEFINE_string(data_dir, ORIENTRACK_SHARED_DATA_DIR, "Shared data folder.");
DEFINE_int32(repeats, 3, "Solves per recording and back-end; the fastest time is reported.");
DEFINE_bool(per_recording, true, "Print a row per recording (else only the means).");

namespace orientrack {
namespace {

constexpr char kTool[] = "compare_backends";

struct Case {
  std::string dataset;
  std::string name;
  std::string imu_path;
  std::string truth_path;
};

std::vector<Case> Cases() {
  std::vector<Case> cases;
  for (const std::string& dataset : SplitCommaList(FLAGS_datasets)) {
    if (dataset == "ece") {
      for (const std::string& n : SplitCommaList(FLAGS_ece_recordings)) {
        cases.push_back({"ece", "imuRaw" + n, FLAGS_data_dir + "/ece276a/imuRaw" + n + ".p",
                         FLAGS_data_dir + "/ece276a/viconRot" + n + ".p"});
      }
    } else if (dataset == "broad") {
      std::vector<std::string> trials = SplitCommaList(FLAGS_broad_trials);
      if (trials.empty()) trials = ListBroadTrials(FLAGS_data_dir);
      for (const std::string& path : trials) {
        const size_t slash = path.find_last_of('/');
        std::string name = path.substr(slash == std::string::npos ? 0 : slash + 1);
        if (name.size() > 4) name = name.substr(0, name.size() - 4);
        cases.push_back({"broad", name, path, path});
      }
    }
  }
  return cases;
}

struct Row {
  int iterations = 0;
  double final_cost = 0, time_s = 0, us_per_sample = 0;
  ErrorFigures errors;
};

int Run() {
  EstimatorOptions base;
  if (const int status = EstimatorOptionsFromFlags(kTool, "", &base); status != 0) return status;
  std::vector<Backend> backends;
  for (const std::string& name : SplitCommaList(FLAGS_backends)) {
    Backend backend;
    if (!ParseBackend(name, &backend)) {
      return FailFlag(kTool, "backends", FLAGS_backends, "unknown back-end '" + name + "'");
    }
    backends.push_back(backend);
  }
  std::printf("%-6s %-44s %-13s %7s %5s %12s %8s %7s | %8s %8s %8s %8s\n", "set", "recording",
              "backend", "samples", "iter", "final_cost", "time_ms", "us/smp", "raw_deg",
              "total", "inclin", "heading");
  std::map<std::string, std::map<std::string, std::vector<Row>>> all;  // dataset -> backend
  std::map<std::string, std::vector<double>> gyro_time;                 // for the ratio
  for (const Case& c : Cases()) {
    std::string error;
    ImuRecording imu;
    CalibrationReport calibration;
    GroundTruth truth;
    if (!LoadImu(c.imu_path, "auto", StaticDetectorOptions(), &imu, &calibration, &error) ||
        !LoadGroundTruth(c.truth_path, &truth, &error)) {
      return Fail(kTool, error);
    }
    if (const int status = EstimatorOptionsFromFlags(kTool, calibration.sensor, &base,
                                                     calibration.static_period.found);
        status != 0) {
      return status;
    }
    for (const Backend backend : backends) {
      EstimatorOptions options = base;
      options.solver.backend = backend;
      if (backend == Backend::kPgd && FLAGS_cost.empty()) options.model.cost_model = CostModel::kReport;
      EstimatorResult result;
      double best_s = 1e300;
      for (int r = 0; r < std::max(1, FLAGS_repeats); ++r) {
        if (!EstimateTrajectory(imu, options, &result, &error)) {
          return Fail(kTool, c.imu_path + ": " + BackendName(backend) + ": " + error);
        }
        best_s = std::min(best_s, result.solve_time_s);
      }
      Row row;
      row.iterations = result.iterations;
      row.final_cost = result.final_cost;
      row.time_s = best_s;
      row.us_per_sample = 1e6 * best_s / static_cast<double>(imu.size());
      if (!EvaluateTrajectory(result.trajectory, truth, &row.errors, &error)) {
        return Fail(kTool, c.truth_path + ": " + error);
      }
      all[c.dataset][BackendName(backend)].push_back(row);
      if (FLAGS_per_recording) {
        std::printf("%-6s %-44s %-13s %7zu %5d %12.5g %8.2f %7.3f | %8.3f %8.3f %8.3f %8.3f\n",
                    c.dataset.c_str(), c.name.c_str(), BackendName(backend), imu.size(),
                    row.iterations, row.final_cost, 1e3 * row.time_s, row.us_per_sample,
                    row.errors.raw_total_deg, row.errors.total_deg, row.errors.inclination_deg,
                    row.errors.heading_deg);
        std::fflush(stdout);
      }
    }
  }
  std::printf("\nMeans over recordings (errors RMSE in degrees; time ratio against gyro on the same run)\n");
  std::printf("%-6s %-13s %5s %8s %9s %9s | %8s %8s %8s %8s\n", "set", "backend", "n", "us/smp",
              "x gyro", "iter", "raw_deg", "total", "inclin", "heading");
  for (const auto& [dataset, by_backend] : all) {
    double gyro_us = 0;
    if (by_backend.count("gyro")) {
      for (const Row& row : by_backend.at("gyro")) gyro_us += row.us_per_sample;
      gyro_us /= static_cast<double>(by_backend.at("gyro").size());
    }
    for (const auto& [backend, rows] : by_backend) {
      Row mean;
      double iterations = 0;
      for (const Row& row : rows) {
        mean.us_per_sample += row.us_per_sample;
        iterations += row.iterations;
        mean.errors.raw_total_deg += row.errors.raw_total_deg;
        mean.errors.total_deg += row.errors.total_deg;
        mean.errors.inclination_deg += row.errors.inclination_deg;
        mean.errors.heading_deg += row.errors.heading_deg;
      }
      const double n = static_cast<double>(rows.size());
      std::printf("%-6s %-13s %5zu %8.3f %9.2f %9.1f | %8.3f %8.3f %8.3f %8.3f\n",
                  dataset.c_str(), backend.c_str(), rows.size(), mean.us_per_sample / n,
                  gyro_us > 0 ? mean.us_per_sample / n / gyro_us : 0.0, iterations / n,
                  mean.errors.raw_total_deg / n, mean.errors.total_deg / n,
                  mean.errors.inclination_deg / n, mean.errors.heading_deg / n);
    }
  }
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags("compare_backends",
                             "compare_backends [--backends=ceres_lm,gyro] [--datasets=ece,broad]",
                             "/bench/", &argc, &argv);
  return orientrack::RunTool("compare_backends", [] { return orientrack::Run(); });
}
