// Device calibration: the sensor errors that belong to the device rather than to one log (gyro
// scale factors, axis non-orthogonality and the gyro triad's rotation against the accelerometer,
// GyroErrorBasis; the accelerometer's biases and scale-factor errors where the options estimate
// them), estimated jointly over several recordings of the device:
//
//   one ceres::Problem = sum over recordings r of the terms of EstimateTrajectory (its own node
//   orientations, velocities, bias knots and heading gauge; estimator/estimator.h), all sharing
//   one gyro error block theta and one accelerometer error block e, with one prior each
//   (TrajectoryProblem with SensorErrorBlocks, estimator/trajectory_problem.h).
//
// The posterior covariance of theta and e comes from ceres::Covariance at the solution, for the
// shared blocks only. An entry the recordings did not observe (posterior sigma not below
// DeviceCalibrationOptions::observed_sigma_ratio times its prior sigma) is shrunk to its prior
// mean, zero, and marked not estimated: it would otherwise carry whatever the model leaves out.
//
// The file schema (ToJson / FromJson) is the calibration_imu --out file; solve_trajectory
// --calibration applies it (ApplyDeviceCalibration), fixed or as a prior.
#ifndef ORIENTRACK_ESTIMATOR_DEVICE_CALIBRATION_H_
#define ORIENTRACK_ESTIMATOR_DEVICE_CALIBRATION_H_

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/cancellation.h"
#include "core/recordings.h"
#include "estimator/estimator.h"
#include "estimator/estimator_options.h"

namespace orientrack {

struct DeviceCalibration {
  std::string sensor;        // the sensor preset of the recordings (core/calibration.h)
  std::string tool_version;  // what wrote it, e.g. "calibrate_imu 0.1.0"
  // The recordings it was fitted on: their file names (no folders: the file travels with the
  // device, not with the calibrating machine) and, in the same order, each file's SHA-256 (hex;
  // empty when the calibration was not made from files).
  std::vector<std::string> recordings;
  std::vector<std::string> recording_sha256;

  // Gyro error parameters theta (GyroErrorBasis order: scale x, y, z [1]; non-orthogonality xy,
  // xz, yz [rad]; rotation xy, xz, yz [rad]); the gyro reports (I + M(theta)) times the rate.
  Eigen::Matrix<double, 9, 1> gyro_error_theta = Eigen::Matrix<double, 9, 1>::Zero();
  // Whether each entry was estimated and observed; the others are zero and are applied as zero.
  std::array<bool, 9> gyro_error_estimated{};
  // The prior sigma each entry was fitted with (0 = not estimated).
  Eigen::Matrix<double, 9, 1> gyro_error_prior_sigma = Eigen::Matrix<double, 9, 1>::Zero();
  // Posterior covariance of theta (ceres::Covariance); rows and columns of entries not
  // estimated are zero.
  Eigen::Matrix<double, 9, 9> gyro_error_covariance = Eigen::Matrix<double, 9, 9>::Zero();
  // The spread of theta between recordings of the device: the standard deviation per entry of
  // the recordings' own gyro errors about gyro_error_theta (a random-effects estimate,
  // EstimateGyroErrorSpread), not the standard error of the mean above. A log solved with
  // DeviceCalibrationMode::kHierarchical takes it as its prior sigma. 0 = every recording the
  // same (an entry held at the device value); a file without the key reads as all 0.
  Eigen::Matrix<double, 9, 1> gyro_error_spread = Eigen::Matrix<double, 9, 1>::Zero();

  // Accelerometer errors: biases x, y, z [g], then scale-factor errors x, y, z [1]; it reports
  // (I + diag(scale)) a + bias. Estimated only where the options' accel sigmas are > 0.
  Eigen::Matrix<double, 6, 1> accel_error = Eigen::Matrix<double, 6, 1>::Zero();
  std::array<bool, 6> accel_error_estimated{};
  Eigen::Matrix<double, 6, 1> accel_error_prior_sigma = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> accel_error_sigma = Eigen::Matrix<double, 6, 1>::Zero();  // posterior

  Eigen::Matrix<double, 9, 1> GyroErrorSigma() const;  // sqrt of the covariance's diagonal
  Eigen::Matrix3d GyroErrorMatrix() const;             // M(theta)
};

struct DeviceCalibrationOptions {
  // An entry counts as observed when its posterior sigma is below this fraction of its prior
  // sigma; otherwise it is shrunk to zero and not applied. Default 0.5 (the recordings must
  // have told at least a factor 4 in variance more than the prior alone).
  double observed_sigma_ratio = 0.5;
  // Also estimate the between-recording spread (gyro_error_spread): each recording is solved on
  // its own as well, with the group priors, and its gyro errors' likelihood (the posterior with
  // the prior divided out) enters EstimateGyroErrorSpread. Default true.
  bool estimate_spread = true;
  // Levenberg-Marquardt iteration cap of the joint solve. Default 100.
  int max_num_iterations = 100;
  // Polled after each iteration; true stops the solve ("interrupted"). May be empty.
  CancelledCallback cancelled;

  bool IsValid(std::string* error) const;
};

// One recording of the device with the options it is solved with (EstimatorOptions::ForSensor
// for its sensor and rest). The shared blocks' priors come from the first recording's options:
// its group sigmas (gyro_scale_prior_sigma, ...) with mean zero; a calibration the options carry
// (gyro_error_prior_mean / _sigma, accel_error_prior_mean / _sigma) is ignored, re-estimated.
struct DeviceRecording {
  std::string name;  // its path, recorded in DeviceCalibration::recordings
  const ImuRecording* imu = nullptr;
  EstimatorOptions options;
};

// The joint solve. Every recording needs the weighted cost and a Ceres back-end (Levenberg-
// Marquardt is used), and at least two nodes. results (may be null): one EstimatorResult per
// recording at the joint solution (trajectory, bias knots, the shared theta; iterations and costs
// of the joint solve). False with *error naming the recording, or "interrupted".
[[nodiscard]] bool CalibrateDevice(const std::vector<DeviceRecording>& recordings,
                                   const std::string& sensor,
                                   const DeviceCalibrationOptions& calibration_options,
                                   DeviceCalibration* calibration,
                                   std::vector<EstimatorResult>* results, std::string* error,
                                   const ProgressCallback& on_iteration = {});

enum class DeviceCalibrationMode {
  kFixed,  // the estimated entries held at their values, the others at zero: theta leaves the solve
  kPrior,  // each estimated entry a prior with its posterior sigma; the others held at zero
  // Each estimated entry a prior with the device's between-recording spread: the log's own gyro
  // errors move away from the device's only as far as its data say. Entries with spread 0 (or
  // not estimated) are held at the device value.
  kHierarchical,
};
const char* DeviceCalibrationModeName(DeviceCalibrationMode mode);  // "fixed", "prior", "hierarchical"
[[nodiscard]] bool ParseDeviceCalibrationMode(const std::string& name,
                                              DeviceCalibrationMode* mode);

// Sets options' gyro_error_prior_mean / _sigma and accel_error_prior_mean / _sigma from the
// calibration. The accelerometer entries are set only with the velocity model (the direction
// model has no accelerometer errors).
void ApplyDeviceCalibration(const DeviceCalibration& calibration, DeviceCalibrationMode mode,
                            EstimatorOptions* options);

// One recording's gyro errors as its own data see them: the Gaussian likelihood of theta in
// information form, information (9 x 9) and information times the estimate (9), zero on entries
// the log was not fitted for. LikelihoodFromPosterior divides the fit's prior (mean zero, sigma
// prior_sigma per entry; 0 = not fitted) out of its posterior (mean, covariance).
struct GyroErrorLikelihood {
  Eigen::Matrix<double, 9, 9> information = Eigen::Matrix<double, 9, 9>::Zero();
  Eigen::Matrix<double, 9, 1> information_mean = Eigen::Matrix<double, 9, 1>::Zero();
};
GyroErrorLikelihood LikelihoodFromPosterior(const Eigen::Matrix<double, 9, 1>& mean,
                                            const Eigen::Matrix<double, 9, 9>& covariance,
                                            const Eigen::Matrix<double, 9, 1>& prior_sigma);

// The random-effects (empirical Bayes) spread: each recording's theta_r ~ N(device_mean,
// diag(spread^2)), observed through its likelihood; spread by expectation-maximisation of the
// marginal likelihood (E: each recording's posterior under the current spread; M: spread^2 = the
// mean squared posterior deviation plus posterior variance). Entries with estimated[k] false stay
// 0. Needs at least two recordings (else all 0).
Eigen::Matrix<double, 9, 1> EstimateGyroErrorSpread(
    const std::vector<GyroErrorLikelihood>& recordings,
    const Eigen::Matrix<double, 9, 1>& device_mean, const std::array<bool, 9>& estimated);

// The file schema. Keys: format ("orientrack device calibration"), format_version (1), sensor,
// tool_version, recordings, gyro_error_theta (9), gyro_error_estimated (9 booleans),
// gyro_error_prior_sigma (9), gyro_error_covariance (9 rows of 9), accel_bias_g (3),
// accel_scale_error (3), accel_error_estimated (6), accel_error_prior_sigma (6),
// accel_error_sigma (6), gyro_error_spread (9; optional, absent = all 0), recording_sha256 (one
// 64-hex-digit string per recording; optional); written for people, not read back: gyro_error_sigma (9),
// gyro_error_matrix (3 rows of 3).
nlohmann::ordered_json ToJson(const DeviceCalibration& calibration);
// Every key read must be present with its type and size, every number finite, sigmas and the
// covariance's diagonal >= 0, the covariance symmetric, entries not estimated zero. On failure
// *error names the key, "key 'gyro_error_theta': element 3: must be finite (got null)";
// *calibration is untouched.
[[nodiscard]] bool FromJson(const nlohmann::ordered_json& json, DeviceCalibration* calibration,
                            std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_ESTIMATOR_DEVICE_CALIBRATION_H_
