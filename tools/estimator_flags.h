// The estimator's flags, shared by solve_trajectory and the benches: one flag per
// EstimatorOptions field, same name, same default (see estimator/estimator_options.h).
// Include from exactly one translation unit per binary (it defines the flags).
#ifndef ORIENTRACK_TOOLS_ESTIMATOR_FLAGS_H_
#define ORIENTRACK_TOOLS_ESTIMATOR_FLAGS_H_

#include <cstdio>
#include <string>

#include <gflags/gflags.h>

#include "estimator/estimator_options.h"
#include "tools/cli.h"

DEFINE_string(backend, "ceres_lm", "Solver: ceres_lm, ceres_dogleg, pgd (the seed's projected "
                                   "gradient descent), gyro (integration only).");
DEFINE_string(cost, "", "Cost model: weighted (noise-whitened, preintegrated nodes, gyro bias) or "
                        "report (the course report's unit-weight cost, a node per sample; 'seed' "
                        "is an alias). Default: report for --backend=pgd, weighted otherwise.");
// EstimatorOptions, flag per field (same names, same defaults: see estimator_options.h).
static const orientrack::EstimatorOptions kDefaults;
DEFINE_double(node_spacing_s, kDefaults.model.node_spacing_s, "Time between trajectory nodes [s]; 0 = every sample.");
DEFINE_double(gyro_noise_rad_s_sqrt_hz, kDefaults.model.gyro_noise_rad_s_sqrt_hz, "Effective gyro noise density [rad/s/sqrt(Hz)].");
DEFINE_double(accel_noise_rad_sqrt_s, kDefaults.model.accel_noise_rad_sqrt_s, "Accelerometer direction noise density [rad*sqrt(s)].");
DEFINE_string(accel_model, "velocity", "Accelerometer model: velocity (inertial, velocity states) or direction (gravity direction).");
DEFINE_double(accel_noise_m_s2_sqrt_hz, kDefaults.model.accel_noise_m_s2_sqrt_hz, "velocity model: accelerometer noise density [m/s^2/sqrt(Hz)].");
DEFINE_double(velocity_sigma_m_s, kDefaults.model.velocity_sigma_m_s, "velocity model: spread of the velocity around zero [m/s].");
DEFINE_double(velocity_correlation_s, kDefaults.model.velocity_correlation_s, "velocity model: time over which velocity_sigma_m_s applies [s].");
DEFINE_double(rest_velocity_sigma_m_s, kDefaults.model.rest_velocity_sigma_m_s, "velocity model: velocity sigma at rest [m/s].");
DEFINE_double(accel_magnitude_tolerance_g, kDefaults.model.accel_magnitude_tolerance_g, "|accel| - 1 g at which a sample's weight halves [g].");
DEFINE_bool(estimate_gyro_bias, kDefaults.model.estimate_gyro_bias, "Estimate the residual gyro bias.");
DEFINE_double(bias_knot_spacing_s, kDefaults.model.bias_knot_spacing_s, "Time between gyro bias knots [s]; 0 = constant bias.");
DEFINE_double(bias_prior_sigma_rad_s, kDefaults.model.bias_prior_sigma_rad_s, "Prior sigma of the residual bias [rad/s].");
DEFINE_double(no_rest_bias_prior_sigma_rad_s, kDefaults.model.no_rest_bias_prior_sigma_rad_s, "Prior sigma of the residual bias for a log without a rest [rad/s].");
DEFINE_double(bias_random_walk_rad_s_sqrt_s, kDefaults.model.bias_random_walk_rad_s_sqrt_s, "Bias random walk [rad/s/sqrt(s)].");
DEFINE_double(gyro_scale_prior_sigma, kDefaults.model.gyro_scale_prior_sigma, "Prior sigma of the gyro scale-factor error [1]; 0 = not estimated. Default by sensor: 0.003 (BROAD, si); ece276a holds its device calibration fixed (data/ece276a_device_calibration.json), and setting any gyro prior flag goes back to a per-log fit with 0.05.");
DEFINE_double(gyro_misalignment_prior_sigma_rad, kDefaults.model.gyro_misalignment_prior_sigma_rad, "Prior sigma of the gyro axes' non-orthogonality (symmetric cross-axis part) [rad]; 0 = not estimated. Default by sensor: 0.02 (BROAD, si); ece276a: its device calibration, fixed (0.05 per log when a gyro prior flag is set).");
DEFINE_double(accel_bias_prior_sigma_g, kDefaults.model.accel_bias_prior_sigma_g, "velocity model: prior sigma of the accelerometer biases left after calibration [g]; 0 = not estimated. Default by sensor.");
DEFINE_double(accel_scale_prior_sigma, kDefaults.model.accel_scale_prior_sigma, "velocity model: prior sigma of the accelerometer scale-factor errors [1]; 0 = not estimated. Default by sensor.");
DEFINE_double(gyro_rotation_prior_sigma_rad, kDefaults.model.gyro_rotation_prior_sigma_rad, "Prior sigma of the gyro triad's rotation against the accelerometer (skew cross-axis part) [rad]; 0 = not estimated. Default 0 (chosen by leave-one-recording-out, bench/loo_defaults).");
DEFINE_bool(analytic_jacobians, kDefaults.solver.analytic_jacobians, "Motion and velocity terms with analytic Jacobians (else autodiff).");
DEFINE_bool(use_rest_periods, kDefaults.model.use_rest_periods, "Use detected rests as bias measurements.");
DEFINE_double(rest_min_duration_s, kDefaults.model.rest_min_duration_s, "Shortest rest [s].");
DEFINE_double(rest_bias_sigma_rad_s, kDefaults.model.rest_bias_sigma_rad_s, "Bias measurement sigma per rest [rad/s].");
DEFINE_bool(detect_gyro_dropouts, kDefaults.model.detect_gyro_dropouts, "Treat a gyro frozen at a non-zero rate while the accelerometer moves as a gap.");
DEFINE_double(max_gap_s, kDefaults.model.max_gap_s, "Intervals longer than this are gaps [s].");
DEFINE_int32(max_num_iterations, kDefaults.solver.max_num_iterations, "Ceres iteration cap.");
DEFINE_double(function_tolerance, kDefaults.solver.function_tolerance, "Ceres back-ends: stop when the cost changes by less than this, relative.");
DEFINE_double(initial_trust_region_radius, kDefaults.solver.initial_trust_region_radius, "Ceres back-ends: initial trust-region radius (Levenberg-Marquardt: 1 / initial damping).");
DEFINE_double(orientation_tolerance_rad, kDefaults.solver.orientation_tolerance_rad, "Ceres back-ends: stop when no node turned by more than this in the last step [rad].");
DEFINE_int32(num_threads, kDefaults.solver.num_threads, "Ceres threads.");
DEFINE_int32(pgd_iterations, kDefaults.solver.pgd_iterations, "pgd: iterations.");
DEFINE_double(pgd_step, kDefaults.solver.pgd_step, "pgd: fixed step.");

namespace orientrack {

// Flags are read here and nowhere else.
// Starts from the defaults for `sensor_name` (EstimatorOptions::ForSensor; "" = generic) and
// applies every flag given on the command line or in a flagfile. False with
// *flag_error = "--flag=value: rule" on a bad flag (nothing printed).
// rest_found = false: the log has no rest (CalibrationReport::static_period.found), so the bias
// prior is no_rest_bias_prior_sigma_rad_s unless --bias_prior_sigma_rad_s is given.
[[nodiscard]] inline bool EstimatorOptionsFromFlags(const std::string& sensor_name,
                                                    EstimatorOptions* options,
                                                    std::string* flag_error,
                                                    bool rest_found = true) {
  // The flags given, as EstimatorOptions fields by name (MakeEstimatorOptions: the same rule as
  // the Python package's keywords). --cost is cost_model's flag; "" (its default) = by backend.
  NamedOptionValues values;
  auto given = [](const char* flag) {
    return !gflags::GetCommandLineFlagInfoOrDie(flag).is_default;
  };
  values.emplace_back("backend", FLAGS_backend);
  if (!FLAGS_cost.empty()) values.emplace_back("cost_model", FLAGS_cost);
  values.emplace_back("accel_model", FLAGS_accel_model);
#define ORIENTRACK_FLAG_OVERRIDES(field, type) \
  if (given(#field)) values.emplace_back(#field, static_cast<type>(FLAGS_##field))
  ORIENTRACK_FLAG_OVERRIDES(accel_noise_m_s2_sqrt_hz, double);
  ORIENTRACK_FLAG_OVERRIDES(velocity_sigma_m_s, double);
  ORIENTRACK_FLAG_OVERRIDES(velocity_correlation_s, double);
  ORIENTRACK_FLAG_OVERRIDES(rest_velocity_sigma_m_s, double);
  ORIENTRACK_FLAG_OVERRIDES(node_spacing_s, double);
  ORIENTRACK_FLAG_OVERRIDES(gyro_noise_rad_s_sqrt_hz, double);
  ORIENTRACK_FLAG_OVERRIDES(accel_noise_rad_sqrt_s, double);
  ORIENTRACK_FLAG_OVERRIDES(accel_magnitude_tolerance_g, double);
  ORIENTRACK_FLAG_OVERRIDES(estimate_gyro_bias, bool);
  ORIENTRACK_FLAG_OVERRIDES(bias_knot_spacing_s, double);
  ORIENTRACK_FLAG_OVERRIDES(no_rest_bias_prior_sigma_rad_s, double);
  ORIENTRACK_FLAG_OVERRIDES(bias_prior_sigma_rad_s, double);
  ORIENTRACK_FLAG_OVERRIDES(bias_random_walk_rad_s_sqrt_s, double);
  ORIENTRACK_FLAG_OVERRIDES(use_rest_periods, bool);
  ORIENTRACK_FLAG_OVERRIDES(analytic_jacobians, bool);
  ORIENTRACK_FLAG_OVERRIDES(gyro_scale_prior_sigma, double);
  ORIENTRACK_FLAG_OVERRIDES(gyro_misalignment_prior_sigma_rad, double);
  ORIENTRACK_FLAG_OVERRIDES(gyro_rotation_prior_sigma_rad, double);
  ORIENTRACK_FLAG_OVERRIDES(accel_bias_prior_sigma_g, double);
  ORIENTRACK_FLAG_OVERRIDES(accel_scale_prior_sigma, double);
  ORIENTRACK_FLAG_OVERRIDES(rest_min_duration_s, double);
  ORIENTRACK_FLAG_OVERRIDES(rest_bias_sigma_rad_s, double);
  ORIENTRACK_FLAG_OVERRIDES(max_gap_s, double);
  ORIENTRACK_FLAG_OVERRIDES(detect_gyro_dropouts, bool);
  ORIENTRACK_FLAG_OVERRIDES(max_num_iterations, int64_t);
  ORIENTRACK_FLAG_OVERRIDES(function_tolerance, double);
  ORIENTRACK_FLAG_OVERRIDES(orientation_tolerance_rad, double);
  ORIENTRACK_FLAG_OVERRIDES(initial_trust_region_radius, double);
  ORIENTRACK_FLAG_OVERRIDES(num_threads, int64_t);
  ORIENTRACK_FLAG_OVERRIDES(pgd_iterations, int64_t);
  ORIENTRACK_FLAG_OVERRIDES(pgd_step, double);
#undef ORIENTRACK_FLAG_OVERRIDES
  std::string error;
  if (!MakeEstimatorOptions(sensor_name, rest_found, values, options, &error)) {
    *flag_error = OptionErrorAsFlag(error);
    const std::string cost_model = "--cost_model=";  // the field's flag is --cost
    if (flag_error->compare(0, cost_model.size(), cost_model) == 0) {
      *flag_error = "--cost=" + flag_error->substr(cost_model.size());
    }
    return false;
  }
  return true;
}

// Prints "tool: error: --flag=value: rule" and returns kExitBadFlags on a bad flag, else 0.
inline int EstimatorOptionsFromFlags(const char* kTool, const std::string& sensor_name,
                                     EstimatorOptions* options, bool rest_found = true) {
  std::string flag_error;
  if (!EstimatorOptionsFromFlags(sensor_name, options, &flag_error, rest_found)) {
    std::fprintf(stderr, "%s: error: %s\n", kTool, flag_error.c_str());
    return kExitBadFlags;
  }
  return 0;
}

}  // namespace orientrack

#endif  // ORIENTRACK_TOOLS_ESTIMATOR_FLAGS_H_
