// solve_trajectory --online: the online estimator (estimator/online_estimator.h) fed from a file
// or, with --imu=-, from standard input as the lines arrive; rows to a file (written at the end,
// atomically) or, with --out=-, to standard output as they become final.
#ifndef ORIENTRACK_TOOLS_ONLINE_SOLVE_H_
#define ORIENTRACK_TOOLS_ONLINE_SOLVE_H_

#include <functional>
#include <string>

#include "estimator/estimator_options.h"
#include "estimator/online_estimator.h"
#include "io/csv.h"

namespace orientrack {

struct OnlineSolveInputs {
  std::string imu_path;      // "-": standard input, the IMU CSV layout (t,gx,gy,gz,ax,ay,az)
  std::string sensor;        // --sensor (for standard input: auto = si, or si, broad)
  std::string out_path;      // "-": standard output
  std::string summary_path;  // "" for none
  TrajectoryCsvFormat format = TrajectoryCsvFormat::kQuaternion;
  OnlineOptions online;  // window_s 0: OnlineOptions::ForSensor's
  bool quiet = false;
};

// The estimator options for a sensor and whether the log has a rest; false with *flag_error
// when the flags do not suit it.
using OptionsForSensor =
    std::function<bool(const std::string& sensor, bool rest_found, EstimatorOptions* options,
                       std::string* flag_error)>;

// Runs it; returns the exit status (0, kExitBadInput with one error line printed, kExitBadFlags,
// kExitInterrupted). Rows already written to standard output stay written on an error.
int RunOnlineSolve(const char* tool, const OnlineSolveInputs& inputs,
                   const OptionsForSensor& options_for_sensor);

}  // namespace orientrack

#endif  // ORIENTRACK_TOOLS_ONLINE_SOLVE_H_
