// The batch orientation estimator: one facade over every back-end.
//
// Problem: node orientations q_world_imu_k (RightQuaternionManifold), node velocities v_k (in
// each node's body frame), gyro bias knots b_j, the gyro error parameters theta (GyroErrorBasis)
// and the accelerometer errors e minimise
//   sum_k |GyroIntegrationResidual(q_k, q_k+1, b_j(k), theta)|^2   motion (preintegrated gyro)
// + sum_k |VelocityResidual(q_k, q_k+1, v_k, v_k+1, e)|^2          specific force vs dv + gravity
// + sum_k |DiagonalPriorResidual(v_k)|^2                           bounded volume; zero at rests
//   (AccelModel::kDirection instead: sum_k |GravityDirectionResidual(q_k)|^2)
// + |DiagonalPriorResidual(b_0)|^2 + sum_rests |DiagonalPriorResidual(b_j(rest) - gyro mean)|^2
// + sum_j |BiasRandomWalkResidual(b_j, b_j+1)|^2
// + |DiagonalPriorResidual(theta)|^2 + |DiagonalPriorResidual(e)|^2
// + |HeadingGaugeResidual(q_0)|^2                                   heading of the first node fixed
// The output has one orientation per IMU sample (InterpolateSamples).
#ifndef ORIENTRACK_ESTIMATOR_ESTIMATOR_H_
#define ORIENTRACK_ESTIMATOR_ESTIMATOR_H_

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/recordings.h"
#include "estimator/estimator_options.h"

namespace orientrack {

// Which gyro error model a log got, and the figures that decided it.
struct GyroErrorModelReport {
  // "none" (no gyro error terms), "fixed" (held at the options' means: a device calibration),
  // "fitted" (the log's own fit, no check asked for or passed), "device" (the check rejected the
  // log's own fit: held at ModelOptions::gyro_error_check_mean), "partial" (the check held the
  // entries held_entries at the device's, the others fitted).
  std::string model = "none";
  bool checked = false;
  double deviation_chi2 = 0.0;  // the fit's distance from the device (checked only)
  double threshold_chi2 = 0.0;
  int fitted_entries = 0;       // free entries of theta in the fit
  std::vector<int> held_entries;  // entries of theta (GyroErrorBasis order) the check held
  // The check rejected the fit and the samples carry the fit's tilt with the re-solve's heading
  // (ModelOptions::gyro_error_check_tilt_from_fit).
  bool tilt_from_fit = false;
  std::string reason;           // in words
};

struct EstimatorResult {
  Trajectory trajectory;                  // one orientation per IMU sample, world <- body
  std::string backend;
  std::string cost_model;
  int iterations = 0;                     // solver iterations taken (0 for gyro)
  double initial_cost = 0.0;              // 1/2 sum |r|^2 of the initial trajectory
  double final_cost = 0.0;
  std::vector<double> iteration_costs;    // [0] = initial, then one per iteration
  std::vector<double> iteration_time_s;   // cumulative solver time at each entry
  double solve_time_s = 0.0;              // preintegration + solve + per-sample output
  // Residual gyro bias per knot (the static-period mean removed).
  std::vector<Eigen::Vector3d> gyro_bias_knots_rad_s;
  double bias_knot_spacing_s = 0.0;
  // Gyro error matrix M: the gyro reports (I + M) times the true rate [1].
  Eigen::Matrix3d gyro_error_matrix = Eigen::Matrix3d::Zero();
  // The same as the parameters theta it is built from (GyroErrorBasis, estimator/preintegration.h).
  Eigen::Matrix<double, 9, 1> gyro_error_theta = Eigen::Matrix<double, 9, 1>::Zero();
  // Accelerometer errors left after calibration: it reports (I + diag(scale)) a + bias.
  Eigen::Vector3d accel_bias_g = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_scale_error = Eigen::Vector3d::Zero();
  size_t nodes = 0;
  size_t rest_periods = 0;
  size_t gyro_dropouts = 0;               // frozen-gyro stretches treated as gaps
  // Where the gyro did not see the motion, as (begin, end) IMU times [s]: its dropouts and the
  // sample gaps over max_gap_s. Across them the trajectory is a guess (the motion term relaxed),
  // so a camera's relative orientation prior there is unknown. Sorted, disjoint.
  std::vector<std::pair<double, double>> blind_intervals_s;
  // With SolverControls::compute_uncertainty (else empty / zero): per IMU sample, the 1-sigma
  // tilt (RMS tilt angle) and heading, the latter relative to the first sample's heading, which
  // the gauge fixes [rad] (estimator/uncertainty.h); the gyro error parameters' posterior
  // covariance (zero rows where held); the time the covariance took (within solve_time_s).
  std::vector<double> tilt_sigma_rad;
  std::vector<double> heading_sigma_rad;
  Eigen::Matrix<double, 9, 9> gyro_error_covariance = Eigen::Matrix<double, 9, 9>::Zero();
  double uncertainty_time_s = 0.0;
  GyroErrorModelReport gyro_error_model;
  std::string termination;                // the solver's reason for stopping, in words
  // Ceres stopped at max_num_iterations before a convergence test passed (NO_CONVERGENCE). pgd
  // runs its fixed pgd_iterations by design and gyro solves nothing: false for both.
  bool hit_iteration_limit = false;
};

// Called after each solver iteration (long solves show progress).
using ProgressCallback = std::function<void(int iteration, double cost)>;

// The IMU must have strictly increasing timestamps, finite samples and at least two samples
// (io's calibration guarantees this; it is checked again here). False with *error otherwise, or
// when the solver fails or is interrupted (Ctrl-C).
[[nodiscard]] bool EstimateTrajectory(const ImuRecording& imu, const EstimatorOptions& options,
                                      EstimatorResult* result, std::string* error,
                                      const ProgressCallback& on_iteration = {});

}  // namespace orientrack

#endif  // ORIENTRACK_ESTIMATOR_ESTIMATOR_H_
