// solve_trajectory: calibrated IMU recording in, orientation trajectory (one row per sample) out.
#include <cstdio>
#include <string>

#include "core/atomic_file.h"
#include "estimator/estimator.h"
#include "estimator/solve_summary.h"
#include "io/csv.h"
#include "io/json.h"
#include "io/load.h"
#include "tools/cli.h"
#include "tools/estimator_flags.h"
#include "tools/interrupt.h"
#include "tools/tool_flags.h"

DEFINE_string(imu, "", "IMU recording: imuRawN.p / .mat (raw counts), a BROAD trial .mat, or a CSV "
                       "with header t,gx,gy,gz,ax,ay,az (s, rad/s, m/s^2). Required.");
DEFINE_string(sensor, "auto", "Sensor: auto (from the file), ece276a (course raw counts), si (rad/s, m/s^2), broad (si with the BROAD IMU latency).");
DEFINE_string(out, "", "Output trajectory CSV (t,qw,qx,qy,qz; world <- body). Required.");
DEFINE_string(summary, "", "Optional summary JSON (iterations, costs, timing, biases).");
DEFINE_bool(quiet, false, "No progress on stderr.");

namespace orientrack {
namespace {

constexpr char kTool[] = "solve_trajectory";

int Run() {
  if (FLAGS_imu.empty()) return FailFlag(kTool, "imu", "", "is required");
  if (FLAGS_out.empty()) return FailFlag(kTool, "out", "", "is required");
  if (!IsSensorChoice(FLAGS_sensor)) {
    return FailFlag(kTool, "sensor", FLAGS_sensor, std::string("must be ") + kSensorChoices);
  }
  EstimatorOptions options;  // flags checked before any file is read, then per sensor below
  if (const int status = EstimatorOptionsFromFlags(kTool, "", &options); status != 0) return status;

  std::string error;
  ImuRecording imu;
  CalibrationReport calibration;
  if (!LoadImu(FLAGS_imu, FLAGS_sensor, StaticDetectorOptions(), &imu, &calibration, &error)) {
    return Fail(kTool, error);
  }
  if (const int status = EstimatorOptionsFromFlags(kTool, calibration.sensor, &options); status != 0) {
    return status;
  }
  if (!FLAGS_quiet) {
    std::fprintf(stderr, "%s: %s: %zu samples over %.1f s, sensor %s, static period %.2f s\n",
                 kTool, FLAGS_imu.c_str(), imu.size(),
                 imu.timestamp_s.back() - imu.timestamp_s.front(), calibration.sensor.c_str(),
                 calibration.static_period.duration_s);
  }
  const ProgressCallback progress = [](int iteration, double cost) {
    if (!FLAGS_quiet) std::fprintf(stderr, "%s: iteration %3d  cost %.6e\n", kTool, iteration, cost);
  };
  options.cancelled = InterruptRequested;
  EstimatorResult result;
  if (!EstimateTrajectory(imu, options, &result, &error, progress)) {
    if (InterruptRequested()) return FailInterrupted(kTool);
    return Fail(kTool, FLAGS_imu + ": " + error);
  }
  if (!WriteTrajectoryCsv(FLAGS_out, result.trajectory, &error)) return Fail(kTool, error);
  const SolveSummary summary = MakeSolveSummary(imu, calibration, result);
  if (!FLAGS_summary.empty() &&
      !WriteFileAtomically(FLAGS_summary, JsonToText(ToJson(summary), /*one_line=*/false) + "\n",
                           &error)) {
    return Fail(kTool, error);
  }
  if (!FLAGS_quiet) {
    std::fprintf(stderr,
                 "%s: %s: %d iterations, cost %.6e -> %.6e, %.1f ms (%.2f us/sample), wrote %s\n",
                 kTool, result.backend.c_str(), result.iterations, result.initial_cost,
                 result.final_cost, 1e3 * result.solve_time_s,
                 1e6 * result.solve_time_s / static_cast<double>(imu.size()), FLAGS_out.c_str());
  }
  if (result.hit_iteration_limit) {
    std::fprintf(stderr, "%s: warning: not converged: %s; raise --max_num_iterations\n", kTool,
                 result.termination.c_str());
  }
  if (!(result.final_cost <= result.initial_cost)) {
    std::fprintf(stderr,
                 "%s: warning: not converged: the cost rose from %.6e to %.6e (%s, cost %s); "
                 "the trajectory is worse than its start\n",
                 kTool, result.initial_cost, result.final_cost, result.backend.c_str(),
                 result.cost_model.c_str());
  }
  return 0;
}

}  // namespace
}  // namespace orientrack

int main(int argc, char** argv) {
  orientrack::ParseToolFlags(
      "solve_trajectory",
      "solve_trajectory --imu=imuRaw1.p --out=traj.csv [--summary=summary.json] "
      "[--backend=ceres_lm] [--flagfile=run.flags]\n"
      "Batch orientation estimate (world <- body, Hamilton, w first) at every IMU sample.",
      "/tools/", &argc, &argv);
  return orientrack::RunTool("solve_trajectory", [] { return orientrack::Run(); });
}
