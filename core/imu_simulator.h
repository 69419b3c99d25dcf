// core::SimulateImu: a 6-axis IMU on a known orientation trajectory, for measuring calibration
// against exact truth (the sensor frame is exactly the trajectory's body frame; the course IMU's
// axes differ from VICON's by about 0.5 deg, which no test on real IMU data can separate).
//
// Sample k is taken at motion instant s_k = t_0 + k / rate_hz (over the trajectory's span) and
// stamped s_k + latency_s (the sensor's clock lags the motion by latency_s). With R = R_world_body,
//   gyro_k  = (I + M_g) w_k + b_g(s_k) + n_g,   w_k = Log(q(s_k-1)^-1 q(s_k)) / (s_k - s_k-1)
//             (the mean body rate over the interval that ends at the sample, as integrating
//             sensors deliver it and as the estimator reads it (estimator/preintegration.cc):
//             q_k = q_k-1 Exp(w_k dt) integrates the noise-free gyro back to the trajectory;
//             sample 0 takes the first interval's rate),
//   accel_k = (I + diag(m_a)) R(s_k)^T (0, 0, g) + b_a(s_k) + n_a   (no translation: specific
//             force of gravity alone, +1 g on z when level),
// with white noise n of density sigma (per-sample standard deviation sigma sqrt(rate_hz)) and
// biases that start at the given values and walk (b_k+1 = b_k + sigma_walk sqrt(dt) N(0, I)).
#ifndef ORIENTRACK_CORE_IMU_SIMULATOR_H_
#define ORIENTRACK_CORE_IMU_SIMULATOR_H_

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "core/recordings.h"

namespace orientrack {

struct ImuSimulationOptions {
  double rate_hz = 100.0;  // samples per second, in (0, 100000]. Default 100.
  // The sample stamped t measures the motion at t - latency_s [s], |latency| <= 10. Default 0.
  double latency_s = 0.0;
  double gravity_m_s2 = 9.80665;  // > 0. Default standard gravity.
  // White noise densities, >= 0: gyro [rad/s/sqrt(Hz)], accelerometer [m/s^2/sqrt(Hz)]. Default 0.
  double gyro_noise_rad_s_sqrt_hz = 0.0;
  double accel_noise_m_s2_sqrt_hz = 0.0;
  // Initial biases [rad/s], [m/s^2], finite. Default 0.
  Eigen::Vector3d gyro_bias_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_m_s2 = Eigen::Vector3d::Zero();
  // Bias random walks, >= 0: [rad/s^2/sqrt(Hz)], [m/s^3/sqrt(Hz)]. Default 0.
  double gyro_bias_walk_rad_s2_sqrt_hz = 0.0;
  double accel_bias_walk_m_s3_sqrt_hz = 0.0;
  // The gyro reads (I + M) times the true rate (scale on the diagonal, axis misalignment and
  // non-orthogonality off it; orientrack's gyro_error_matrix), |M| entries < 0.5. Default 0.
  Eigen::Matrix3d gyro_error_matrix = Eigen::Matrix3d::Zero();
  // Accelerometer scale errors per axis, each in (-0.5, 0.5). Default 0.
  Eigen::Vector3d accel_scale_error = Eigen::Vector3d::Zero();
  uint64_t seed = 1;  // noise and walk seed: same seed, same samples. Default 1.
  // On failure sets *error, e.g. "ImuSimulationOptions::rate_hz = 0: must be > 0".
  [[nodiscard]] bool IsValid(std::string* error) const;
};

// trajectory: strictly increasing time. *imu: accelerometer in g (as every ImuRecording), source
// "simulated". Fails on invalid options or a trajectory spanning less than two sample periods.
[[nodiscard]] bool SimulateImu(const Trajectory& trajectory, const ImuSimulationOptions& options,
                               ImuRecording* imu, std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_IMU_SIMULATOR_H_
