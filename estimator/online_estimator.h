// The online estimator: the batch's model (estimator/estimator.h) solved over a sliding window of
// nodes as the samples arrive, a fixed-lag smoother that runs on the robot.
//
// Every node_spacing_s a node is added and the window's problem solved (Levenberg-Marquardt from
// the last solution, its steps taken here on the Ceres problem's own cost functions and
// manifolds: one window update). Nodes older than window_s leave the
// window: their terms, linearised at the current estimate, are eliminated onto the states that
// stay (the Schur complement, a dense square-root information prior, MarginalPriorResidual), so
// the window carries everything the dropped samples said. The state (orientations, velocities,
// bias knots) lives here, outside the problems, which are rebuilt for each update.
//
// What differs from the batch, and why:
// - gyro error parameters held at the preset's device calibration (ModelOptions::
//   gyro_error_check_mean, else gyro_error_prior_mean; zero without one): a per-log fit needs the
//   whole log, and its check (docs/trust.md) too;
// - rests and gyro dropouts are detected as they happen (the batch's rules, run forward): a
//   rest's bias prior is on the knot of its middle as far as the window still holds it; a
//   dropout is known gyro_dropout_min_s after it began, so the rows already emitted (lag 0)
//   used the frozen rate, while the window is solved with it replaced by zero as in the batch;
// - a sample's orientation is final once it is lag_s old: at lag 0 the newest node's state
//   propagated with the gyro (causal: a prefix of the log gives the same rows), at lag > 0 the
//   window's smoothed nodes interpolated as in the batch.
// Samples, duplicates and bad input follow the calibration's policy (core/calibration.h): a
// repeated timestamp is dropped and counted, time going backwards or a non-finite value is one
// error naming the sample, after which the estimator refuses further input (rows already
// returned stay valid).
#ifndef ORIENTRACK_ESTIMATOR_ONLINE_ESTIMATOR_H_
#define ORIENTRACK_ESTIMATOR_ONLINE_ESTIMATOR_H_

#include <array>
#include <memory>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/recordings.h"
#include "estimator/estimator_options.h"

namespace orientrack {

struct OnlineOptions {
  // A sample's orientation is emitted once the newest sample is lag_s later [s]. Default 0.
  double lag_s = 0.0;
  // Span of the nodes solved together [s]; at least lag_s plus one node spacing is kept.
  // Default 0.6 s; ForSensor gives the sensor type's (bench/online_bench).
  double window_s = 0.6;
  // Levenberg-Marquardt iterations per window update (each starts from the last solution).
  // Default 1 (bench/online_bench: 2 or 3 change no figure).
  int max_iterations = 1;
  // The window is solved every this many new nodes (between solves the newest node is
  // predicted with the gyro). Default 0: automatic, 1 at lags under 1 s, 2 from 1 s (a row that
  // becomes final a second later is still solved in several windows: on the shared BROAD trials
  // lag 1 s 1.424 / 0.360 -> 1.424 / 0.362 deg, 1.51 -> 1.28 us per sample on the longest; ECE 1-9
  // 2.712 -> 2.705 at 4.64 -> 3.47 us; bench/online_bench --nodes_per_update).
  int nodes_per_update = 0;
  // The value used: nodes_per_update, or the automatic one.
  int NodesPerUpdate() const {
    if (nodes_per_update > 0) return nodes_per_update;
    return lag_s >= 1.0 ? 2 : 1;
  }
  // Estimate the log's gyro error parameters in the window (the preset's group priors around
  // the device calibration, carried by the marginal prior) instead of holding the device's;
  // with the preset's check (ModelOptions::gyro_error_check_*) after every window solve: once
  // rejected, held at the device's. Default false.
  bool estimate_gyro_errors = false;
  [[nodiscard]] bool IsValid(std::string* error) const;

  // The defaults of a sensor type, chosen by bench/online_bench on the shared recordings
  // (leave-one-recording-out, paired one-standard-error rule over windows 0.6, 1, 2 s):
  // "ece276a" window 2 s (lag 0: 2.98 deg total against 3.07 at 1 s); "broad" and the rest
  // 0.6 s, the rule's choice among the windows within the speed target of 1.5 us per sample on
  // the longest trial (lag 0 1.439 deg; 1 s 1.438; 2 s 1.423 at 1.9 us per sample, over it).
  static OnlineOptions ForSensor(const std::string& sensor_name);
};

struct OnlineStats {
  size_t samples = 0;             // accepted
  size_t duplicates_dropped = 0;  // repeated timestamps
  size_t nodes = 0;               // nodes made
  size_t knots = 0;               // bias knots made: one per knot interval a node falls in
  size_t updates = 0;             // window solves
  size_t marginalised_nodes = 0;
  size_t rests = 0;               // rests seen
  size_t gyro_dropouts = 0;       // frozen-gyro stretches treated as gaps
  // With estimate_gyro_errors and a check (ModelOptions::gyro_error_check_*): 1 once the fit
  // was rejected and theta held at the device's, when and at which chi2.
  size_t gyro_error_rejections = 0;
  double gyro_error_rejected_at_s = 0.0;  // after the first sample
  double gyro_error_rejected_chi2 = 0.0;
  size_t rows = 0;                // rows emitted
  double solve_time_s = 0.0;      // inside Add / Finish
};

class OnlineEstimator {
 public:
  // `options` as for EstimateTrajectory (a Ceres back-end, the weighted cost); checked by the
  // first Add.
  OnlineEstimator(const EstimatorOptions& options, const OnlineOptions& online);
  ~OnlineEstimator();
  OnlineEstimator(const OnlineEstimator&) = delete;
  OnlineEstimator& operator=(const OnlineEstimator&) = delete;

  // One sample: time [s], gyro [rad/s], accelerometer [g], body frame. Rows that became final
  // are appended to *rows (its timestamps increase across calls). False with *error on invalid
  // options or input; later calls then fail too.
  [[nodiscard]] bool Add(double t_s, const Eigen::Vector3d& gyro_rad_s,
                         const Eigen::Vector3d& accel_g, Trajectory* rows, std::string* error);
  // Every sample of `chunk` in turn (its source names it in errors).
  [[nodiscard]] bool Add(const ImuRecording& chunk, Trajectory* rows, std::string* error);
  // End of input: the window solved once more with the last sample as a node, and every row
  // not yet emitted appended, from the final window. No Add afterwards.
  [[nodiscard]] bool Finish(Trajectory* rows, std::string* error);

  // The causal orientation at the newest sample (the newest node propagated with the gyro).
  // False before the first sample.
  bool Current(double* t_s, Eigen::Quaterniond* q_world_body) const;

  const OnlineStats& stats() const;
  // The gyro error matrix M the estimator holds (the gyro reads (I + M) times the true rate).
  Eigen::Matrix3d GyroErrorMatrix() const;
  // Percentile (0-100) of the window update times [ms]; 0 before the first update.
  double UpdatePercentileMs(double percentile) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_ESTIMATOR_ONLINE_ESTIMATOR_H_
