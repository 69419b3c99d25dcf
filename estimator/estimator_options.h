// Options of the batch orientation estimator, in two parts: the model (ModelOptions: what is
// estimated, priors, noise, detectors) and the solver controls (SolverControls: back-end,
// stopping rules, threads, cancellation). Every physical parameter carries its unit. The member
// defaults are the generic ones; EstimatorOptions::ForSensor gives one set per sensor type
// (ece276a, broad, si), each chosen by leave-one-recording-out on recordings of that type.
#ifndef ORIENTRACK_ESTIMATOR_ESTIMATOR_OPTIONS_H_
#define ORIENTRACK_ESTIMATOR_ESTIMATOR_OPTIONS_H_

#include <cstdint>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "core/cancellation.h"

namespace orientrack {

// The solver back-ends, all behind EstimateTrajectory().
enum class Backend {
  kCeresLm,      // Levenberg-Marquardt on Ceres over RightQuaternionManifold (default)
  kCeresDogleg,  // Powell's dogleg on Ceres, same problem
  kPgd,          // the seed's projected gradient descent: fixed step, renormalise after each step
  kGyro,         // gyro integration only (no accelerometer), from the initial tilt
};
const char* BackendName(Backend backend);
[[nodiscard]] bool ParseBackend(const std::string& name, Backend* backend);

// Which cost the back-ends minimise.
enum class CostModel {
  // Noise-whitened motion and gravity terms, nodes every node_spacing_s, gyro bias estimated.
  kWeighted,
  // The course report's cost (the seed implementation's): a node per sample, unit weights on
  // both terms, no bias, no gauge. Named "report" ("seed" is accepted as an alias).
  kReport,
};
const char* CostModelName(CostModel model);
[[nodiscard]] bool ParseCostModel(const std::string& name, CostModel* model);

// How the accelerometer enters the cost.
enum class AccelModel {
  // Inertial: a velocity per node (in its body frame); the world-frame specific force integrated
  // between nodes must equal the velocity change plus gravity; a prior keeps the velocity near
  // zero. Linear acceleration is absorbed by the velocity instead of being read as tilt.
  kVelocity,
  // The accelerometer direction as a direct measurement of the tilt (the seed's h(q)).
  kDirection,
};
const char* AccelModelName(AccelModel model);
[[nodiscard]] bool ParseAccelModel(const std::string& name, AccelModel* model);

// The model: what is estimated, its priors, its noise, and the detectors that shape the
// problem (rests, dropouts, gaps). Together with the data it fixes the cost function.
struct ModelOptions {
  CostModel cost_model = CostModel::kWeighted;

  // Time between trajectory nodes (orientation parameter blocks); gyro samples between nodes are
  // preintegrated. The output still has one orientation per IMU sample. 0 = a node per sample.
  // Default 0.2 s.
  double node_spacing_s = 0.2;

  // Effective gyro noise density driving the motion term: white noise plus what the model leaves
  // out (scale factor, misalignment). Default 0.01 rad/s/sqrt(Hz).
  double gyro_noise_rad_s_sqrt_hz = 0.01;
  // Accelerometer direction noise density: the angle between measured and true gravity directions,
  // dominated by linear acceleration. Together with the gyro noise it sets the time over which
  // the accelerometer is averaged, about accel / gyro = 3 s. Default 0.03 rad*sqrt(s).
  double accel_noise_rad_sqrt_s = 0.03;
  AccelModel accel_model = AccelModel::kVelocity;
  // kVelocity: accelerometer noise density (white noise plus vibration and scale errors).
  // Default 0.1 m/s^2/sqrt(Hz).
  double accel_noise_m_s2_sqrt_hz = 0.1;
  // kVelocity: spread of the velocity around zero [m/s] over velocity_correlation_s: the IMU stays
  // in a bounded volume. Default 0.5 m/s over 1 s.
  double velocity_sigma_m_s = 0.5;
  double velocity_correlation_s = 1.0;
  // kVelocity: velocity sigma while at rest (zero-velocity update). Default 0.01 m/s.
  double rest_velocity_sigma_m_s = 0.01;
  // kDirection: a sample whose |accel| departs from 1 g by this much gets half the weight (Cauchy
  // fall-off): taps, vibration and linear acceleration. Default 0.1 g.
  double accel_magnitude_tolerance_g = 0.1;

  // Residual gyro bias (after the static-period mean is removed) estimated as a random walk.
  bool estimate_gyro_bias = true;
  // Time between bias knots [s]: 0 = one constant bias for the whole recording, else >= 0.1.
  // Default 10 s.
  double bias_knot_spacing_s = 10.0;
  // Prior standard deviation of the residual bias at the start. Default 0.002 rad/s; when the
  // log has no rest to measure the zero-rate level, ForSensor(name, false) sets
  // no_rest_bias_prior_sigma_rad_s here.
  double bias_prior_sigma_rad_s = 0.002;
  // The bias prior for a log without a rest (the zero-rate level is the preset's nominal one, or
  // zero for SI data). Default 0.05 rad/s: the ece276a gyro levels spread by about 2 counts
  // (0.034 rad/s) across the shared recordings; an SI gyro's uncalibrated offset is of that order.
  double no_rest_bias_prior_sigma_rad_s = 0.05;
  // Bias random walk between knots. Default 1e-4 rad/s/sqrt(s).
  double bias_random_walk_rad_s_sqrt_s = 1e-4;

  // Prior sigma of the gyro scale-factor error per axis, estimated with the trajectory (the
  // accelerometer observes it when the body tilts); 0 = not estimated. Default 0.003 (chosen on
  // BROAD trials; checked by leave-one-out in bench/loo_defaults).
  double gyro_scale_prior_sigma = 0.003;
  // Prior sigma of the gyro axes' non-orthogonality, the symmetric cross-axis part
  // (M_ab + M_ba) / sqrt(2) [rad] (GyroErrorBasis); 0 = not estimated. Default 0.02: by
  // leave-one-recording-out on the 14 BROAD trials, scale and non-orthogonality together give
  // 0.744 deg total against 1.138 with the scale alone and 1.283 with neither.
  double gyro_misalignment_prior_sigma_rad = 0.02;
  // Prior sigma of the gyro triad's rotation against the accelerometer's frame, the skew
  // cross-axis part (M_ab - M_ba) / sqrt(2) [rad]; 0 = not estimated. Only the accelerometer
  // sees it, through tilt, so it can trade for tilt errors. Default 0, chosen by
  // leave-one-recording-out (bench/loo_defaults, one-standard-error rule) on the shared BROAD
  // trials: with 0.02 the fit wins in-sample (0.729 against 0.744 deg total on 14 trials) but
  // loses leave-one-out (0.756) and raises the inclination on held-out trials.
  double gyro_rotation_prior_sigma_rad = 0.0;

  // kVelocity: prior sigma of the accelerometer biases left after calibration [g] and of its
  // scale-factor errors [1], estimated with the trajectory (observable as the body takes
  // different orientations); 0 = not estimated. Default 0: BROAD's IMU is calibrated, and on the
  // ECE tuning recordings 1-3 it did not help once the ece276a preset's sensitivity was right
  // (at 300 mV/g it found the x and y scale factors 6-12% high, which led to the 330 mV/g there).
  double accel_bias_prior_sigma_g = 0.0;
  double accel_scale_prior_sigma = 0.0;

  // The device's sensor errors known beforehand, as a device calibration gives them
  // (ApplyDeviceCalibration, estimator/device_calibration.h). Prior means of the gyro error
  // parameters theta (9 entries, GyroErrorBasis order) and of the accelerometer errors (6:
  // biases x, y, z [g], then scale-factor errors x, y, z [1]); empty = zero.
  std::vector<double> gyro_error_prior_mean;
  std::vector<double> accel_error_prior_mean;
  // Per-entry prior sigmas (same layouts) replacing the group sigmas above; 0 = held at its mean.
  // Empty = the group sigmas. Every entry 0: the block is constant and leaves the solve (a fixed
  // device calibration: the linear solver no longer carries the 9 global gyro parameters).
  // Not among EstimatorOptionFields (they are not scalars).
  std::vector<double> gyro_error_prior_sigma;
  std::vector<double> accel_error_prior_sigma;

  // The per-log check of a fitted gyro error model (the fit needs no ground truth to be
  // doubted): after the solve, the fit's distance from the device's gyro errors
  // gyro_error_check_mean (9, GyroErrorBasis order) in its own posterior covariance,
  // chi2 = d^T C^-1 d over the fitted entries. Above gyro_error_check_chi2 the log's data pull
  // theta further from the device than they can support (unmodelled motion read as gyro error:
  // on BROAD trial 15 the fit moved heading by 4 deg), and the log is solved again with theta
  // held at the device's. Empty mean or a threshold of 0 = no check. Not among
  // EstimatorOptionFields.
  std::vector<double> gyro_error_check_mean;
  double gyro_error_check_chi2 = 0.0;
  // What a rejected fit holds at the device's: true (default) every entry; false only the
  // entries that deviate, one at a time the one that carries the most chi2, until the rest's chi2
  // given them is within the threshold (CheckGyroErrorFit, estimator/gyro_error_check.h). By
  // leave-one-recording-out over BROAD 17 (bench/gyro_model_loo) holding every entry generalises
  // (total 0.966 against 1.124: the entries left free take up what the held one carried).
  bool gyro_error_check_hold_all = true;
  // A rejected fit's tilt is kept: each sample's orientation is the re-solve's heading on the
  // fit's tilt (detail::CombineTiltAndHeading). The check doubts the heading, which only the gyro
  // measures; the tilt the accelerometer measures in both solves, and the fit's explains it
  // better (BROAD trial 15: inclination 0.53 with theta held, 0.36 with the fit's tilt, heading
  // unchanged). By leave-one-recording-out over BROAD 17 (bench/gyro_model_loo) total /
  // inclination 0.970 / 0.268 -> 0.966 / 0.257 (in-sample 0.910 / 0.267 -> 0.906 / 0.257); no
  // trial worse. The sigmas are the re-solve's.
  bool gyro_error_check_tilt_from_fit = true;

  // Rests detected anywhere in the recording measure the bias directly (the gyro reads its bias
  // when the body does not turn), which makes the vertical bias observable.
  bool use_rest_periods = true;
  double rest_min_duration_s = 1.0;       // Default 1 s.
  // Max |gyro| per axis (static bias removed). Default 0.02 rad/s.
  double rest_max_gyro_rad_s = 0.02;
  double rest_max_accel_g = 0.02;         // max |accel| deviation from window mean. Default 0.02 g.
  double rest_bias_sigma_rad_s = 2e-4;    // bias measurement sigma per rest. Default 2e-4 rad/s.

  // Gyro dropouts (DetectGyroDropouts in estimator/preintegration.h) are treated like gaps: the
  // frozen rate is replaced by zero and the motion term across them relaxed.
  bool detect_gyro_dropouts = true;            // Default true.
  double gyro_dropout_min_s = 0.3;             // Default 0.3 s.
  double gyro_dropout_tolerance_rad_s = 0.02;  // Default 0.02 rad/s (about one ece276a count).
  double gyro_dropout_min_rate_rad_s = 0.05;   // Default 0.05 rad/s.
  double gyro_dropout_accel_g = 0.05;          // Default 0.05 g.
  // ... and the frozen rate turns gravity this far from where the accelerometer sees it.
  double gyro_dropout_mismatch_rad = 0.087;    // Default 0.087 rad (5 degrees).

  // An interval longer than this is a gap: the motion term across it is relaxed by
  // gap_rate_sigma_rad_s * gap. Default 0.1 s.
  double max_gap_s = 0.1;
  double gap_rate_sigma_rad_s = 1.0;      // Default 1 rad/s.

  // The factors the uncertainty's tilt and heading sigmas are multiplied by: the motion and
  // accelerometer noise densities above are set for accuracy (they include what the model leaves
  // out), which makes the raw covariance conservative; the factors are fitted per sensor type
  // for 95 % 2-sigma coverage by leave-one-recording-out (bench/uncertainty_bench): ece276a
  // 0.982 / 0.269, broad 0.292 / 0.274. Default 1 (a generic si sensor has no recordings to fit
  // them on: the raw covariance, conservative).
  double tilt_sigma_scale = 1.0;
  double heading_sigma_scale = 1.0;
  // The uncertainty of gyro error entries held at their means (a device calibration held fixed,
  // or the check's fallback to the device): per entry (9, GyroErrorBasis order) the sigma the
  // covariance gives them, a device calibration's sqrt(standard error^2 + spread^2); the log's
  // own data then narrow it. Only for a fully held theta; empty = held entries exact. Not among
  // EstimatorOptionFields.
  std::vector<double> gyro_error_held_sigma;

  // On failure sets *error, e.g. "ModelOptions::node_spacing_s = -1: must be >= 0".
  [[nodiscard]] bool IsValid(std::string* error) const;
};

// How the cost is minimised: the back-end and its controls (iterations, tolerances, threads,
// cancellation), and what is computed besides the trajectory. They change how close to the
// minimum a solve ends and how fast, not which minimum (as ceres::Solver::Options against
// ceres::Problem::Options).
struct SolverControls {
  Backend backend = Backend::kCeresLm;

  // The motion and velocity terms with hand-written Jacobians (GyroIntegrationCost, VelocityCost)
  // instead of autodiff (GyroIntegrationResidual, VelocityResidual); same residuals, checked
  // against each other in the tests.
  // Default true.
  bool analytic_jacobians = true;

  // The Ceres back-ends' stopping rules.
  int max_num_iterations = 50;            // Default 50.
  // Initial trust-region radius (Levenberg-Marquardt: 1 / the initial damping). The start is
  // close (complementary filter, velocities solved for it), so start near Gauss-Newton: at
  // Ceres' default 1e4 the damping held back the weakly observed heading drift (BROAD mean 6.6
  // iterations against 3.5 here). Default 1e8.
  double initial_trust_region_radius = 1e8;
  // Stop when no node turned by more than this in the last step [rad]: the answer no longer
  // moves; 0 = no such test. Default 1e-3 rad (0.06 degrees; 1e-4 changed no error figure by
  // more than 0.003 deg and took 25% more iterations).
  double orientation_tolerance_rad = 1e-3;
  // ... or when the cost changes by less than this, relative. A heading drift costs little, so
  // a loose cost test stops before the heading settles (at 1e-6, BROAD trial 18 stopped with a
  // heading error of 0.49 deg instead of the converged 0.22). Default 1e-10.
  double function_tolerance = 1e-10;
  int num_threads = 1;                    // Default 1.

  // Also compute the solve's marginal covariances at the solution:
  // EstimatorResult's per-sample tilt and heading sigmas and the gyro errors' covariance. Ceres
  // back-ends only. One sparse Cholesky factorisation and its selected inverse (estimator/
  // uncertainty.h): about 0.4x the solve on the longest BROAD trial; off by default. Not among
  // EstimatorOptionFields (solve_trajectory --uncertainty, Python solve(uncertainty=True)).
  bool compute_uncertainty = false;

  // pgd back-end (the seed's values by default).
  int pgd_iterations = 20;                // Default 20.

  double pgd_step = 0.001;                // Default 0.001 (per unit gradient).

  // Polled after every iteration; when it returns true the solve stops with "interrupted".
  // May be empty (never cancelled). The tools wire it to Ctrl-C.
  CancelledCallback cancelled;

  // On failure sets *error, e.g.
  // "SolverControls::max_num_iterations = 0: must be in [1, 100000]".
  [[nodiscard]] bool IsValid(std::string* error) const;
};

// A solve's options: the model and the solver controls.
struct EstimatorOptions {
  ModelOptions model;
  SolverControls solver;

  // The defaults for a sensor preset (core/calibration.h): one set per sensor type, each chosen on
  // a few recordings of that type (the model's defaults; the solver controls are the same for
  // every sensor). "ece276a": the board's device calibration held fixed
  // (gyro_error_prior_mean; gyro_error_prior_sigma all 0): by leave-one-recording-out over ECE
  // 1-9 (bench/device_calibration_loo) 2.604 / 1.210 deg against 3.704 / 1.302 for the per-log
  // fit it replaced. That fit is what its priors give when one is set (MakeEstimatorOptions then
  // drops the preset's calibration; chosen on recordings 1-3): gyro_scale_prior_sigma and
  // gyro_misalignment_prior_sigma_rad 0.05 (the course board's gyro is far from its datasheet),
  // gyro rotation not estimated: by leave-one-recording-out on ECE recordings 1-9 the best
  // candidate in all 9 folds, 3.704 / 1.302 deg with the -10 ms latency (scale 0.01 alone 4.586 /
  // 1.565, nothing 5.724 / 2.480; bench/loo_defaults). Any other name: the defaults above
  // (BROAD, by leave-one-out).
  // rest_found = false (CalibrationReport::static_period.found): the log has no rest, so
  // bias_prior_sigma_rad_s = no_rest_bias_prior_sigma_rad_s.
  static EstimatorOptions ForSensor(const std::string& sensor_name, bool rest_found = true);

  // Both parts' IsValid (the message names the part: "ModelOptions::node_spacing_s = -1: ...").
  [[nodiscard]] bool IsValid(std::string* error) const;
};

// EstimatorOptions by field name, as solve_trajectory's flags (tools/estimator_flags.h) and the
// Python package's solve() keywords set them: one rule for both, so that the same names give the
// same options.
enum class OptionType { kBool, kInt, kDouble, kString };
struct OptionField {
  const char* name;
  OptionType type;
};
// Every scalar field a caller may set (all but `cancelled` and the vectors): backend, the
// model's fields in declaration order, then the solver controls'. kString fields:
// backend (BackendName), cost_model (CostModelName), accel_model (AccelModelName).
const std::vector<OptionField>& EstimatorOptionFields();

// A value given for a field. A kDouble field takes an integer too; nothing else converts.
using OptionValue = std::variant<bool, int64_t, double, std::string>;
using NamedOptionValues = std::vector<std::pair<std::string, OptionValue>>;

// The options a solve of a recording uses: EstimatorOptions::ForSensor(sensor_name, rest_found),
// then `values` in order (a repeated name: the last wins). Two fields depend on others unless
// given themselves: without a rest (rest_found = false) bias_prior_sigma_rad_s is
// no_rest_bias_prior_sigma_rad_s (as given); cost_model is report for backend pgd, weighted
// otherwise. The result must pass IsValid. False with *error in IsValid's form
// "Type::field = value: rule": a value of the wrong type as "EstimatorOptions::backend = nope:
// must be ceres_lm, ceres_dogleg, pgd or gyro" or "EstimatorOptions::max_num_iterations = 2.5:
// must be an integer", an invalid value as its part's IsValid says it ("ModelOptions::
// node_spacing_s = -1: must be >= 0"), an unknown name as "EstimatorOptions has no field 'nodes'".
[[nodiscard]] bool MakeEstimatorOptions(const std::string& sensor_name, bool rest_found,
                                        const NamedOptionValues& values, EstimatorOptions* options,
                                        std::string* error);

// Every field of EstimatorOptionFields() with its value in `options` (strings by name).
NamedOptionValues EstimatorOptionValues(const EstimatorOptions& options);

}  // namespace orientrack

#endif  // ORIENTRACK_ESTIMATOR_ESTIMATOR_OPTIONS_H_
