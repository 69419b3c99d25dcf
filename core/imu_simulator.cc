#include "core/imu_simulator.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "core/calibration.h"
#include "core/option_error.h"
#include "core/quaternion.h"
#include "core/units.h"

namespace orientrack {
namespace {

constexpr char kType[] = "ImuSimulationOptions";

// N(0, I) samples times `scale`.
Eigen::Vector3d Gaussian(std::mt19937_64* rng, double scale) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const double x = normal(*rng), y = normal(*rng), z = normal(*rng);
  return scale * Eigen::Vector3d(x, y, z);
}

}  // namespace

bool ImuSimulationOptions::IsValid(std::string* error) const {
  if (!CheckRanges(kType,
                   {{"rate_hz", rate_hz, true},
                    {"gravity_m_s2", gravity_m_s2, true},
                    {"gyro_noise_rad_s_sqrt_hz", gyro_noise_rad_s_sqrt_hz, false},
                    {"accel_noise_m_s2_sqrt_hz", accel_noise_m_s2_sqrt_hz, false},
                    {"gyro_bias_walk_rad_s2_sqrt_hz", gyro_bias_walk_rad_s2_sqrt_hz, false},
                    {"accel_bias_walk_m_s3_sqrt_hz", accel_bias_walk_m_s3_sqrt_hz, false}},
                   error)) {
    return false;
  }
  if (rate_hz > 100000.0) return FailOption(kType, "rate_hz", rate_hz, "must be <= 100000", error);
  // Far beyond any sensor's, so that a sample stays a number: white noise and bias walk
  // densities, then the constant biases.
  struct Most {
    const char* field;
    double value;
    double most;
    const char* rule;
  };
  for (const Most& m :
       {Most{"gyro_noise_rad_s_sqrt_hz", gyro_noise_rad_s_sqrt_hz, 1.0, "must be <= 1"},
        Most{"accel_noise_m_s2_sqrt_hz", accel_noise_m_s2_sqrt_hz, 10.0, "must be <= 10"},
        Most{"gyro_bias_walk_rad_s2_sqrt_hz", gyro_bias_walk_rad_s2_sqrt_hz, 1.0, "must be <= 1"},
        Most{"accel_bias_walk_m_s3_sqrt_hz", accel_bias_walk_m_s3_sqrt_hz, 10.0,
             "must be <= 10"}}) {
    if (m.value > m.most) return FailOption(kType, m.field, m.value, m.rule, error);
  }
  if (!(std::abs(latency_s) <= 10.0)) {
    return FailOption(kType, "latency_s", latency_s, "must be finite, within 10 s", error);
  }
  if (!(gyro_bias_rad_s.cwiseAbs().maxCoeff() <= 10.0)) {
    return FailOption(kType, "gyro_bias_rad_s", gyro_bias_rad_s.cwiseAbs().maxCoeff(),
                      "must be finite, at most 10 rad/s per axis", error);
  }
  if (!(accel_bias_m_s2.cwiseAbs().maxCoeff() <= 100.0)) {
    return FailOption(kType, "accel_bias_m_s2", accel_bias_m_s2.cwiseAbs().maxCoeff(),
                      "must be finite, at most 100 m/s^2 per axis", error);
  }
  if (!(gyro_error_matrix.array().abs() < kMaxSensorError).all()) {
    return FailOption(kType, "gyro_error_matrix", gyro_error_matrix.cwiseAbs().maxCoeff(),
                      "entries must be finite and below 0.5 in magnitude", error);
  }
  if (!(accel_scale_error.array().abs() < kMaxSensorError).all()) {
    return FailOption(kType, "accel_scale_error", accel_scale_error.cwiseAbs().maxCoeff(),
                      "must be finite and below 0.5 in magnitude", error);
  }
  return true;
}

bool SimulateImu(const Trajectory& trajectory, const ImuSimulationOptions& options,
                 ImuRecording* imu, std::string* error) {
  if (!options.IsValid(error)) return false;
  const double dt_s = 1.0 / options.rate_hz;
  if (trajectory.size() < 2 ||
      !(trajectory.timestamp_s.back() - trajectory.timestamp_s.front() >= 2.0 * dt_s)) {
    *error = "the trajectory spans less than two sample periods (" + std::to_string(dt_s) +
             " s each)";
    return false;
  }
  const double t0_s = trajectory.timestamp_s.front();
  const size_t count =
      static_cast<size_t>(std::floor((trajectory.timestamp_s.back() - t0_s) / dt_s)) + 1;
  ImuRecording out;
  out.source = "simulated";
  out.timestamp_s.reserve(count);
  out.gyro_rad_s.reserve(count);
  out.accel_g.reserve(count);
  std::mt19937_64 rng(options.seed);
  const double gyro_sample_sigma = options.gyro_noise_rad_s_sqrt_hz * std::sqrt(options.rate_hz);
  const double accel_sample_sigma = options.accel_noise_m_s2_sqrt_hz * std::sqrt(options.rate_hz);
  Eigen::Vector3d gyro_bias = options.gyro_bias_rad_s;
  Eigen::Vector3d accel_bias = options.accel_bias_m_s2;
  const Eigen::Matrix3d gyro_gain = Eigen::Matrix3d::Identity() + options.gyro_error_matrix;
  const Eigen::Vector3d accel_gain = Eigen::Vector3d::Ones() + options.accel_scale_error;
  const Eigen::Vector3d gravity_world(0.0, 0.0, options.gravity_m_s2);
  // Orientations at the motion instants s_0 .. s_count-1.
  QuaternionVector q(count);
  for (size_t k = 0; k < count; ++k) {
    const double s_k = t0_s + static_cast<double>(k) * dt_s;
    if (!trajectory.Interpolate(std::min(s_k, trajectory.timestamp_s.back()), &q[k])) {
      *error = "interpolation failed at " + std::to_string(s_k) + " s";
      return false;
    }
  }
  for (size_t k = 0; k < count; ++k) {
    const double s_k = t0_s + static_cast<double>(k) * dt_s;
    const Eigen::Quaterniond& q_now = q[k];
    // The mean rate over the interval that ends at s_k (sample 0: the first interval's).
    const size_t end = std::max<size_t>(k, 1);
    const Eigen::Vector3d rate_rad_s =
        Log<double>((q[end - 1].conjugate() * q[end]).normalized()) / dt_s;
    const Eigen::Vector3d specific_force_m_s2 = q_now.conjugate() * gravity_world;
    const Eigen::Vector3d gyro = gyro_gain * rate_rad_s + gyro_bias +
                                 Gaussian(&rng, gyro_sample_sigma);
    const Eigen::Vector3d accel_m_s2 = accel_gain.cwiseProduct(specific_force_m_s2) + accel_bias +
                                       Gaussian(&rng, accel_sample_sigma);
    out.timestamp_s.push_back(s_k + options.latency_s);
    out.gyro_rad_s.push_back(gyro);
    out.accel_g.push_back(accel_m_s2 / kStandardGravityMS2);
    gyro_bias += Gaussian(&rng, options.gyro_bias_walk_rad_s2_sqrt_hz * std::sqrt(dt_s));
    accel_bias += Gaussian(&rng, options.accel_bias_walk_m_s3_sqrt_hz * std::sqrt(dt_s));
  }
  *imu = std::move(out);
  return true;
}

}  // namespace orientrack
