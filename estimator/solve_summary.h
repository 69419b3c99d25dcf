// What one solve did, as solve_trajectory writes it (--summary) and evaluate_trajectory and the
// benches read it back: the file schema of a solve, with ToJson / FromJson.
//
// Two gyro offsets, not to be confused: the zero-rate level is what calibration removed before
// the solve (for raw ADC counts the reading at zero rate times the nominal scale, about 6.3 rad/s
// on the course board; for SI sensors the static-period mean); the gyro bias is what the
// estimator found left after that, per bias knot.
#ifndef ORIENTRACK_ESTIMATOR_SOLVE_SUMMARY_H_
#define ORIENTRACK_ESTIMATOR_SOLVE_SUMMARY_H_

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/calibration.h"
#include "core/recordings.h"
#include "estimator/estimator.h"

namespace orientrack {

struct SolveSummary {
  std::string imu;         // the recording's source (its path)
  std::string sensor;      // calibration preset used
  std::string backend;     // BackendName()
  std::string cost_model;  // CostModelName()
  size_t samples = 0;      // IMU samples after calibration
  size_t nodes = 0;
  int iterations = 0;
  double initial_cost = 0.0;  // 1/2 sum |r|^2; NaN is written as null
  double final_cost = 0.0;
  // The solver did not stop at its iteration cap and the final cost is not above the initial
  // cost (pgd, which has no convergence test, counts when its cost did not rise).
  bool converged = false;
  std::string termination;  // the solver's reason for stopping, in words
  double solve_time_s = 0.0;
  // Removed by calibration before the solve, body frame (CalibrationReport).
  Eigen::Vector3d gyro_zero_rate_level_rad_s = Eigen::Vector3d::Zero();
  // The residual gyro bias the estimator found, one per knot (EstimatorResult).
  std::vector<Eigen::Vector3d> gyro_bias_knots_rad_s;
  double bias_knot_spacing_s = 0.0;
  // The gyro reports (I + M) times the true rate.
  Eigen::Matrix3d gyro_error_matrix = Eigen::Matrix3d::Zero();
  // The accelerometer reports (I + diag(scale)) a + bias.
  Eigen::Vector3d accel_bias_g = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_scale_error = Eigen::Vector3d::Zero();
  double static_period_s = 0.0;
  size_t rest_periods = 0;
  size_t gyro_dropouts = 0;
  size_t duplicates_dropped = 0;
  size_t gaps = 0;
  std::vector<double> iteration_costs;   // [0] = initial, then one per iteration
  std::vector<double> iteration_time_s;  // cumulative solver time at each entry
  // Written (key gyro_error_model: model, checked, deviation_chi2, threshold_chi2,
  // fitted_entries, held_entries, reason), not read back.
  GyroErrorModelReport gyro_error_model;
  // With the uncertainty (SolverControls::compute_uncertainty): keys final_tilt_sigma_deg,
  // final_heading_sigma_deg (the last sample's) and uncertainty_time_s, written only then and
  // not read back.
  bool has_uncertainty = false;
  double final_tilt_sigma_deg = 0.0;
  double final_heading_sigma_deg = 0.0;
  double uncertainty_time_s = 0.0;

  // Written to the file too (keys us_per_sample, gyro_bias_rad_s), not read back.
  double UsPerSample() const;
  // Mean of the knots; zero without knots.
  Eigen::Vector3d MeanGyroBiasRadS() const;
};

// Whether a result counts as converged (SolveSummary::converged).
bool IsConverged(const EstimatorResult& result);
// Why a result does not count as converged, in one line; "" when it does. `iterations_option`
// is how the caller names max_num_iterations ("--max_num_iterations" for a tool), e.g.
// "not converged: NO_CONVERGENCE ...; raise --max_num_iterations" or "not converged: the cost
// rose from 1.000000e+00 to 2.000000e+00 (pgd, cost weighted); the trajectory is worse than its
// start".
std::string ConvergenceWarning(const EstimatorResult& result, const std::string& iterations_option);

SolveSummary MakeSolveSummary(const ImuRecording& imu, const CalibrationReport& calibration,
                              const EstimatorResult& result);

// Keys in the order of the fields; 3-vectors as [x, y, z], the knots as [[x, y, z], ...], the
// gyro error matrix as its rows [[M_xx, M_xy, M_xz], ...].
nlohmann::ordered_json ToJson(const SolveSummary& summary);
// Every key ToJson writes except the derived ones must be present with its type; other keys
// are ignored. On failure *error names the key: "key 'iterations': expected an integer, got a
// string", "key 'gyro_error_matrix': row 2: expected 3 numbers, got 2"; *summary is untouched.
[[nodiscard]] bool FromJson(const nlohmann::ordered_json& json, SolveSummary* summary,
                            std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_ESTIMATOR_SOLVE_SUMMARY_H_
