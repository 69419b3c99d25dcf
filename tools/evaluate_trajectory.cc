// Scores an orientation trajectory against ground truth and optionally draws plots.
//
//   evaluate_trajectory --trajectory=traj.csv --truth=../shared/data/ece276a/viconRot1.p
//       [--plots_dir=out/] [--summary=ceres.json,ekf.json] [--json_out=scores.json]
//
// Prints one JSON line: raw_total_deg, total_deg, inclination_deg, heading_deg,
// heading_offset_deg, samples, truth_invalid. Exit status: 0 success, 1 bad input file, 2 bad
// flags.
#include <gflags/gflags.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "core/atomic_file.h"
#include "core/quaternion.h"
#include "core/units.h"
#include "estimator/solve_summary.h"
#include "eval/metrics.h"
#include "eval/plots.h"
#include "io/csv.h"
#include "io/json.h"
#include "io/load.h"
#include "tools/cli.h"
#include "tools/output_paths.h"
#include "tools/tool_flags.h"

DEFINE_string(trajectory, "",
              "Estimated trajectory: CSV with header t,qw,qx,qy,qz (world <- body), or any "
              "ground-truth file (its valid samples). Required.");
DEFINE_string(truth, "",
              "Ground truth: viconRotN.p / viconRotN.mat (scored at its timestamps, estimate "
              "slerped there), a BROAD trial .mat (scored on its movement mask), or a trajectory "
              "CSV t,qw,qx,qy,qz. Required.");
DEFINE_string(plots_dir, "",
              "If set, write rpy.png (roll/pitch/yaw of estimate and truth), error.png (errors "
              "over time) and, with --summary, cost.png into this folder (created if missing).");
DEFINE_string(summary, "",
              "Comma-separated solve_trajectory summary JSON files (SolveSummary; their "
              "\"iteration_costs\", labelled by \"backend\"), overlaid in cost.png. Needs "
              "--plots_dir.");
DEFINE_string(json_out, "", "If set, also write the JSON scores to this file (atomically).");
DEFINE_string(aligned_out, "",
              "If set, write the trajectory turned by the constant world rotation that best "
              "aligns it with the truth (aligned_total_deg) as a CSV t,qw,qx,qy,qz: stitched, "
              "it is the panorama after its best constant rotation.");

namespace orientrack {
namespace {

constexpr char kToolName[] = "evaluate_trajectory";

struct Flags {
  std::string trajectory;
  std::string truth;
  std::string plots_dir;
  std::vector<std::string> summaries;
  std::string json_out;
  std::string aligned_out;
};

// The one place flags are read. False after printing the error (exit status 2).
bool ReadFlags(Flags* flags, int* exit_status) {
  const auto bad = [&](const char* flag, const std::string& value, const std::string& rule) {
    *exit_status = FailFlag(kToolName, flag, value, rule);
    return false;
  };
  if (FLAGS_trajectory.empty()) {
    return bad("trajectory", "", "is required (the estimated trajectory CSV)");
  }
  if (FLAGS_truth.empty()) {
    return bad("truth", "",
               "is required (viconRotN.p/.mat, a BROAD trial .mat or a trajectory CSV)");
  }
  if (const int status =
          CheckOutputFolderFlag(kToolName, "plots_dir", FLAGS_plots_dir, /*create_parents=*/true);
      status != 0) {
    *exit_status = status;
    return false;
  }
  if (const int status = CheckOutputFileFlag(kToolName, "json_out", FLAGS_json_out); status != 0) {
    *exit_status = status;
    return false;
  }
  if (const int status = CheckOutputFileFlag(kToolName, "aligned_out", FLAGS_aligned_out);
      status != 0) {
    *exit_status = status;
    return false;
  }
  std::vector<FileFlag> inputs = {{"trajectory", FLAGS_trajectory}, {"truth", FLAGS_truth}};
  for (const std::string& summary : SplitCommaList(FLAGS_summary)) {
    inputs.push_back({"summary", summary});
  }
  if (const int status = CheckOutputsAreNotInputs(
          kToolName, inputs, {{"json_out", FLAGS_json_out}, {"aligned_out", FLAGS_aligned_out}});
      status != 0) {
    *exit_status = status;
    return false;
  }
  flags->aligned_out = FLAGS_aligned_out;
  flags->trajectory = FLAGS_trajectory;
  flags->truth = FLAGS_truth;
  flags->plots_dir = FLAGS_plots_dir;
  flags->json_out = FLAGS_json_out;
  if (!FLAGS_summary.empty()) {
    flags->summaries = SplitCommaList(FLAGS_summary);
    for (const std::string& summary : flags->summaries) {
      if (summary.empty()) {
        return bad("summary", FLAGS_summary, "empty entry in the comma-separated list");
      }
    }
    if (flags->plots_dir.empty()) {
      return bad("summary", FLAGS_summary, "is only used for cost.png: it needs --plots_dir");
    }
  }
  return true;
}

// One summary's costs, and the name of the recording it solved (for the plot's title).
bool ReadCostSeries(const std::string& path, CostSeries* series, std::string* recording,
                    std::string* error) {
  nlohmann::ordered_json json;
  if (!ReadJsonObjectFile(path, &json, error)) return false;
  SolveSummary summary;
  if (!FromJson(json, &summary, error)) {
    *error = path + ": " + *error;
    return false;
  }
  if (std::none_of(summary.iteration_costs.begin(), summary.iteration_costs.end(),
                   [](double cost) { return std::isfinite(cost); })) {
    *error = path + ": key 'iteration_costs': no finite cost to plot";
    return false;
  }
  series->costs = std::move(summary.iteration_costs);
  series->label = summary.backend + " (cost " + summary.cost_model + ")";
  *recording = std::filesystem::path(summary.imu).filename().string();
  return true;
}

RollPitchYawSeries TrajectoryRpy(const std::string& label, const Trajectory& trajectory) {
  RollPitchYawSeries series;
  series.label = label;
  series.timestamp_s = trajectory.timestamp_s;
  for (const Eigen::Quaterniond& q : trajectory.q_world_body) {
    series.rpy_deg.push_back(RollPitchYaw(q.normalized()) * kRadToDeg);
  }
  return series;
}

RollPitchYawSeries TruthRpy(const std::string& label, const GroundTruth& truth) {
  RollPitchYawSeries series;
  series.label = label;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (!truth.valid[i]) continue;
    series.timestamp_s.push_back(truth.timestamp_s[i]);
    series.rpy_deg.push_back(RollPitchYaw(truth.q_world_body[i].normalized()) * kRadToDeg);
  }
  return series;
}

bool WritePlots(const Flags& flags, const Trajectory& estimate, const GroundTruth& truth,
                const ErrorSeries& errors, const ErrorFigures& figures,
                const std::vector<CostSeries>& costs, const std::vector<std::string>& recordings,
                std::string* error) {
  std::error_code ec;
  std::filesystem::create_directories(flags.plots_dir, ec);
  if (ec || !std::filesystem::is_directory(flags.plots_dir)) {
    *error = flags.plots_dir + ": cannot create the plots folder" +
             (ec ? ": " + ec.message() : std::string(": exists and is not a folder"));
    return false;
  }
  const std::string trajectory_name = std::filesystem::path(flags.trajectory).filename().string();
  const std::string truth_name = std::filesystem::path(flags.truth).filename().string();
  const std::string dir = flags.plots_dir + "/";

  PlotOptions options;
  // One time origin for every plot: the estimate's first row, i.e. the first IMU sample of a
  // solve_trajectory output (it has one row per IMU sample).
  options.time_origin_s = estimate.timestamp_s.front();
  options.time_origin_name = "first IMU sample";
  options.title = trajectory_name + " vs " + truth_name + ": roll, pitch, yaw (ZYX)";
  if (!PlotRollPitchYaw({TruthRpy("truth", truth), TrajectoryRpy("estimate", estimate)}, options,
                        dir + "rpy.png", error)) {
    return false;
  }

  char figures_text[200];
  std::snprintf(figures_text, sizeof(figures_text),
                "RMSE total %.2f, inclination %.2f, heading %.2f deg (offset %.2f deg removed)",
                figures.total_deg, figures.inclination_deg, figures.heading_deg,
                figures.heading_offset_deg);
  options.title = trajectory_name + " vs " + truth_name + ": " + figures_text;
  if (!PlotErrorOverTime(errors.timestamp_s, errors.total_error_deg, errors.inclination_error_deg,
                         errors.heading_error_deg, options, dir + "error.png", error)) {
    return false;
  }

  if (!costs.empty()) {
    std::vector<std::string> names;
    for (const std::string& recording : recordings) {
      const std::string name = recording.empty() ? "?" : recording;
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
    std::string title;
    for (const std::string& name : names) title += (title.empty() ? "" : ", ") + name;
    options.title = title + ": cost per iteration, relative to each back-end's initial cost";
    if (!PlotCostPerIteration(costs, options, dir + "cost.png", error)) return false;
  }
  return true;
}

int Run(const Flags& flags) {
  std::string error;
  Trajectory estimate;
  if (!LoadTrajectory(flags.trajectory, &estimate, &error)) return Fail(kToolName, error);
  GroundTruth truth;
  if (!LoadGroundTruth(flags.truth, &truth, &error)) return Fail(kToolName, error);
  // Every input is read before anything is written: a bad summary leaves no plots behind.
  std::vector<CostSeries> costs(flags.summaries.size());
  std::vector<std::string> recordings(flags.summaries.size());
  for (size_t k = 0; k < flags.summaries.size(); ++k) {
    if (!ReadCostSeries(flags.summaries[k], &costs[k], &recordings[k], &error)) {
      return Fail(kToolName, error);
    }
  }
  if (truth.valid.size() != truth.size()) {
    return Fail(kToolName, flags.truth + ": ground truth has " + std::to_string(truth.size()) +
                               " samples but " + std::to_string(truth.valid.size()) +
                               " validity flags");
  }

  ErrorFigures figures;
  ErrorSeries errors;
  if (!EvaluateTrajectory(estimate, truth, &figures, &error,
                          flags.plots_dir.empty() ? nullptr : &errors)) {
    return Fail(kToolName, error);
  }
  const nlohmann::ordered_json scores = ScoresToJson(figures, truth);
  const std::string line = JsonToText(scores, /*one_line=*/true) + "\n";

  if (!flags.plots_dir.empty() &&
      !WritePlots(flags, estimate, truth, errors, figures, costs, recordings, &error)) {
    return Fail(kToolName, error);
  }
  if (!flags.json_out.empty() && !WriteFileAtomically(flags.json_out, line, &error)) {
    return Fail(kToolName, error);
  }
  if (!flags.aligned_out.empty()) {
    Trajectory aligned = estimate;
    for (Eigen::Quaterniond& q : aligned.q_world_body) {
      q = (figures.world_alignment.conjugate() * q).normalized();
    }
    if (!WriteTrajectoryCsv(flags.aligned_out, aligned, &error)) return Fail(kToolName, error);
  }
  std::cout << line << std::flush;
  return std::cout ? 0 : Fail(kToolName, "cannot write to stdout");
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(
      orientrack::kToolName,
      "scores an orientation trajectory against ground truth.\n"
      "  evaluate_trajectory --trajectory=traj.csv --truth=viconRot1.p [--plots_dir=DIR]\n"
      "      [--summary=a.json,b.json] [--json_out=scores.json] [--aligned_out=aligned.csv]\n"
      "Prints one JSON line: raw_total_deg (no alignment), total_deg, inclination_deg,\n"
      "heading_deg (after removing one constant heading offset, heading_offset_deg),\n"
      "aligned_total_deg (after removing one constant world rotation), samples,\n"
      "truth_invalid. RMSE in degrees. Exit status: 0 ok, 1 bad input file, 2 bad flags.",
      "/evaluate_trajectory.cc", &argc, &argv);
  orientrack::Flags flags;
  int exit_status = 0;
  if (!orientrack::ReadFlags(&flags, &exit_status)) return exit_status;
  return orientrack::RunTool(orientrack::kToolName, [&flags] { return orientrack::Run(flags); });
}
