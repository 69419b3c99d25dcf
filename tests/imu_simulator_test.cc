#include "core/imu_simulator.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/quaternion.h"
#include "core/units.h"

namespace orientrack {
namespace {

// A body turning about a tilted axis at a varying rate, sampled at 50 Hz.
Trajectory Wobble(double duration_s) {
  Trajectory trajectory;
  for (double t = 0.0; t <= duration_s + 1e-9; t += 0.02) {
    const Eigen::Vector3d v(0.3 * std::sin(1.3 * t), 0.2 * std::cos(0.7 * t) - 0.2, 0.8 * t);
    trajectory.timestamp_s.push_back(100.0 + t);
    trajectory.q_world_body.push_back(Exp<double>(v));
  }
  return trajectory;
}

TEST(SimulateImu, NoiseFreeSamplesIntegrateBackToTheTrajectory) {
  const Trajectory truth = Wobble(4.0);
  ImuSimulationOptions options;
  options.rate_hz = 200.0;
  options.latency_s = 0.004;
  ImuRecording imu;
  std::string error;
  ASSERT_TRUE(SimulateImu(truth, options, &imu, &error)) << error;
  ASSERT_EQ(imu.size(), 801u);
  EXPECT_EQ(imu.source, "simulated");
  EXPECT_NEAR(imu.timestamp_s[0], 100.004, 1e-12);  // stamped latency after the motion
  EXPECT_NEAR(imu.timestamp_s[1] - imu.timestamp_s[0], 0.005, 1e-12);
  // The estimator's convention: gyro[k] is the mean rate over [s_k-1, s_k].
  Eigen::Quaterniond q;
  ASSERT_TRUE(truth.Interpolate(100.0, &q));
  double worst_rad = 0.0, worst_g = 0.0;
  for (size_t k = 1; k < imu.size(); ++k) {
    q = (q * Exp<double>(imu.gyro_rad_s[k] * 0.005)).normalized();
    Eigen::Quaterniond expected;
    ASSERT_TRUE(truth.Interpolate(imu.timestamp_s[k] - options.latency_s, &expected));
    worst_rad = std::max(worst_rad, q.angularDistance(expected));
    // Specific force: gravity's reaction, +1 g up, in the body frame.
    worst_g = std::max(worst_g, (imu.accel_g[k] - expected.conjugate() * Eigen::Vector3d::UnitZ() *
                                                       (options.gravity_m_s2 / kStandardGravityMS2))
                                    .norm());
  }
  EXPECT_LT(worst_rad, 1e-9);
  EXPECT_LT(worst_g, 1e-12);
}

TEST(SimulateImu, ErrorsAreTheOnesAskedFor) {
  const Trajectory truth = Wobble(20.0);
  ImuSimulationOptions clean;
  clean.rate_hz = 100.0;
  ImuSimulationOptions noisy = clean;
  noisy.gyro_noise_rad_s_sqrt_hz = 0.01;        // 0.1 rad/s per sample at 100 Hz
  noisy.accel_noise_m_s2_sqrt_hz = 0.05;        // 0.5 m/s^2 per sample
  noisy.gyro_bias_rad_s = Eigen::Vector3d(0.01, -0.02, 0.03);
  noisy.gyro_error_matrix = Eigen::Vector3d(0.01, 0.0, -0.02).asDiagonal();
  ImuRecording a, b;
  std::string error;
  ASSERT_TRUE(SimulateImu(truth, clean, &a, &error)) << error;
  ASSERT_TRUE(SimulateImu(truth, noisy, &b, &error)) << error;
  ASSERT_EQ(a.size(), b.size());
  Eigen::Vector3d mean_residual = Eigen::Vector3d::Zero(), sum_sq = Eigen::Vector3d::Zero();
  double accel_sum_sq = 0.0;
  for (size_t k = 0; k < a.size(); ++k) {
    const Eigen::Vector3d expected =
        (Eigen::Matrix3d::Identity() + noisy.gyro_error_matrix) * a.gyro_rad_s[k] +
        noisy.gyro_bias_rad_s;
    const Eigen::Vector3d residual = b.gyro_rad_s[k] - expected;
    mean_residual += residual;
    sum_sq += residual.cwiseAbs2();
    accel_sum_sq += ((b.accel_g[k] - a.accel_g[k]) * kStandardGravityMS2).squaredNorm();
  }
  const double n = static_cast<double>(a.size());
  EXPECT_LT((mean_residual / n).norm(), 0.01);  // zero-mean noise around (I + M) w + b
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(std::sqrt(sum_sq[i] / n), 0.1, 0.01);
  EXPECT_NEAR(std::sqrt(accel_sum_sq / (3 * n)), 0.5, 0.05);
  // Same seed, same samples.
  ImuRecording again;
  ASSERT_TRUE(SimulateImu(truth, noisy, &again, &error));
  EXPECT_EQ(again.gyro_rad_s[123], b.gyro_rad_s[123]);
}

TEST(SimulateImu, BadOptionsAndTrajectoriesAreRefused) {
  ImuSimulationOptions options;
  std::string error;
  options.rate_hz = 0.0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "ImuSimulationOptions::rate_hz = 0: must be > 0");
  options = ImuSimulationOptions();
  options.gyro_noise_rad_s_sqrt_hz = -1;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("gyro_noise_rad_s_sqrt_hz"), std::string::npos);
  options = ImuSimulationOptions();
  options.gyro_error_matrix(0, 1) = NAN;
  EXPECT_FALSE(options.IsValid(&error));
  ImuRecording imu;
  Trajectory short_one = Wobble(0.0);
  EXPECT_FALSE(SimulateImu(short_one, ImuSimulationOptions(), &imu, &error));
  EXPECT_NE(error.find("less than two sample periods"), std::string::npos) << error;
}

}  // namespace
}  // namespace orientrack
