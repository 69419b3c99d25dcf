#include "estimator/online_estimator.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "core/imu_simulator.h"
#include "core/quaternion.h"
#include "estimator/estimator.h"

namespace orientrack {
namespace {

// Two seconds at rest, then a body turning about all three axes at up to ~2 rad/s.
Trajectory Motion(double duration_s) {
  Trajectory trajectory;
  for (double t = 0.0; t <= duration_s + 1e-9; t += 0.005) {
    const double s = std::max(0.0, t - 2.0);
    const Eigen::Vector3d v(0.5 * std::sin(1.1 * s), 0.4 * std::sin(0.6 * s + 0.3 * s * s / 30.0),
                            0.9 * s + 0.6 * std::sin(0.4 * s));
    trajectory.timestamp_s.push_back(t);
    trajectory.q_world_body.push_back(Exp<double>(v));
  }
  return trajectory;
}

ImuRecording Simulate(const Trajectory& truth) {
  ImuSimulationOptions options;
  options.rate_hz = 100.0;
  options.gyro_noise_rad_s_sqrt_hz = 0.0005;
  options.accel_noise_m_s2_sqrt_hz = 0.005;
  options.gyro_bias_rad_s = Eigen::Vector3d(0.004, -0.003, 0.002);
  ImuRecording imu;
  std::string error;
  EXPECT_TRUE(SimulateImu(truth, options, &imu, &error)) << error;
  return imu;
}

// RMS tilt error [deg] of rows against the truth (heading is a free gauge per run).
double TiltRmsDeg(const Trajectory& rows, const Trajectory& truth) {
  double sum = 0.0;
  size_t n = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    Eigen::Quaterniond expected;
    if (!truth.Interpolate(rows.timestamp_s[i], &expected)) continue;
    const Eigen::Vector3d up = rows.q_world_body[i].conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_true = expected.conjugate() * Eigen::Vector3d::UnitZ();
    const double angle = std::acos(std::clamp(up.dot(up_true), -1.0, 1.0));
    sum += angle * angle;
    ++n;
  }
  return n > 0 ? std::sqrt(sum / static_cast<double>(n)) * 180.0 / M_PI : 1e9;
}

bool RunOnline(const ImuRecording& imu, size_t count, const OnlineOptions& online,
               Trajectory* rows, OnlineStats* stats, std::string* error) {
  OnlineEstimator estimator(EstimatorOptions::ForSensor("si", true), online);
  for (size_t i = 0; i < count; ++i) {
    if (!estimator.Add(imu.timestamp_s[i], imu.gyro_rad_s[i], imu.accel_g[i], rows, error)) {
      return false;
    }
  }
  if (stats != nullptr) *stats = estimator.stats();
  return true;
}

TEST(OnlineEstimator, LagZeroIsCausalAndAccurate) {
  const Trajectory truth = Motion(40.0);
  const ImuRecording imu = Simulate(truth);
  OnlineOptions online;
  Trajectory whole, half;
  OnlineStats stats;
  std::string error;
  ASSERT_TRUE(RunOnline(imu, imu.size(), online, &whole, &stats, &error)) << error;
  ASSERT_TRUE(RunOnline(imu, imu.size() / 2, online, &half, nullptr, &error)) << error;
  // At lag 0 every sample's row comes with it.
  ASSERT_EQ(whole.size(), imu.size());
  ASSERT_EQ(half.size(), imu.size() / 2);
  double worst_rad = 0.0;
  for (size_t i = 0; i < half.size(); ++i) {
    ASSERT_EQ(half.timestamp_s[i], whole.timestamp_s[i]);
    worst_rad = std::max(worst_rad, half.q_world_body[i].angularDistance(whole.q_world_body[i]));
  }
  EXPECT_LE(worst_rad, 1e-6);
  EXPECT_GT(stats.marginalised_nodes, 100u);  // the window slid
  EXPECT_GE(stats.rests, 1u);                 // the start
  EXPECT_LT(TiltRmsDeg(whole, truth), 0.5);
}

TEST(OnlineEstimator, SmoothedRowsComeLagLateAndMatchTheBatch) {
  const Trajectory truth = Motion(30.0);
  const ImuRecording imu = Simulate(truth);
  OnlineOptions online;
  online.lag_s = 1.0;
  OnlineEstimator estimator(EstimatorOptions::ForSensor("si", true), online);
  Trajectory rows;
  std::string error;
  for (size_t i = 0; i < imu.size(); ++i) {
    const size_t before = rows.size();
    ASSERT_TRUE(estimator.Add(imu.timestamp_s[i], imu.gyro_rad_s[i], imu.accel_g[i], &rows, &error));
    for (size_t r = before; r < rows.size(); ++r) {
      EXPECT_GE(imu.timestamp_s[i] - rows.timestamp_s[r], 1.0 - 1e-9);
    }
  }
  EXPECT_LT(rows.size(), imu.size());
  ASSERT_TRUE(estimator.Finish(&rows, &error)) << error;
  ASSERT_EQ(rows.size(), imu.size());
  for (size_t r = 1; r < rows.size(); ++r) ASSERT_GT(rows.timestamp_s[r], rows.timestamp_s[r - 1]);

  EstimatorResult batch;
  ASSERT_TRUE(EstimateTrajectory(imu, EstimatorOptions::ForSensor("si", true), &batch, &error))
      << error;
  const double online_deg = TiltRmsDeg(rows, truth);
  const double batch_deg = TiltRmsDeg(batch.trajectory, truth);
  EXPECT_LT(online_deg, batch_deg + 0.1) << "batch " << batch_deg;
  EXPECT_GT(estimator.UpdatePercentileMs(50), 0.0);
  EXPECT_GE(estimator.UpdatePercentileMs(99), estimator.UpdatePercentileMs(50));
  // At a lag of 1 s the window is solved every second node (OnlineOptions::NodesPerUpdate).
  const OnlineStats& stats = estimator.stats();
  EXPECT_LE(stats.updates, stats.nodes / 2 + 2) << stats.nodes;
  EXPECT_GE(stats.updates, stats.nodes / 2 - 2) << stats.nodes;
}

TEST(OnlineEstimator, AnHourLongGapIsOneKnotAndTheRowsGoOn) {
  // 20 s of motion, then the same motion again an hour later: the knots the gap spans hold no
  // node and are left out (one bias walk term across them), so the window stays small.
  const Trajectory first = Motion(20.0);
  ImuRecording imu = Simulate(first);
  const size_t before_gap = imu.size();
  const ImuRecording again = Simulate(first);
  const double shift_s = 3600.0 + imu.timestamp_s.back() - again.timestamp_s.front() + 0.01;
  for (size_t i = 0; i < again.size(); ++i) {
    imu.timestamp_s.push_back(again.timestamp_s[i] + shift_s);
    imu.gyro_rad_s.push_back(again.gyro_rad_s[i]);
    imu.accel_g.push_back(again.accel_g[i]);
  }
  Trajectory shifted;
  for (size_t i = 0; i < first.size(); ++i) {
    shifted.timestamp_s.push_back(first.timestamp_s[i] + shift_s);
    shifted.q_world_body.push_back(first.q_world_body[i]);
  }
  OnlineOptions online;
  Trajectory rows;
  OnlineStats stats;
  std::string error;
  ASSERT_TRUE(RunOnline(imu, imu.size(), online, &rows, &stats, &error)) << error;
  ASSERT_EQ(rows.size(), imu.size());
  // Bias knots every 10 s (the si preset): two or three per 20 s stretch, not the gap's 360.
  EXPECT_LE(stats.knots, 8u);
  Trajectory after;
  for (size_t r = before_gap; r < rows.size(); ++r) {
    after.timestamp_s.push_back(rows.timestamp_s[r]);
    after.q_world_body.push_back(rows.q_world_body[r]);
  }
  // The first rows after the gap too: its motion term predicts the accelerometer's tilt (the
  // gyro's prediction across the gap had them 37 deg off).
  EXPECT_LT(TiltRmsDeg(after, shifted), 0.2);
  Trajectory first_row;
  first_row.timestamp_s = {after.timestamp_s.front()};
  first_row.q_world_body = {after.q_world_body.front()};
  EXPECT_LT(TiltRmsDeg(first_row, shifted), 1.0);
}

TEST(OnlineOptions, NodesPerUpdateIsChosenByTheLagUnlessGiven) {
  OnlineOptions online;
  EXPECT_EQ(online.NodesPerUpdate(), 1);
  online.lag_s = 0.999;
  EXPECT_EQ(online.NodesPerUpdate(), 1);
  online.lag_s = 1.0;
  EXPECT_EQ(online.NodesPerUpdate(), 2);
  online.nodes_per_update = 3;
  EXPECT_EQ(online.NodesPerUpdate(), 3);
  std::string error;
  EXPECT_TRUE(online.IsValid(&error)) << error;
  online.nodes_per_update = -1;
  EXPECT_FALSE(online.IsValid(&error));
  EXPECT_NE(error.find("nodes_per_update"), std::string::npos) << error;
}

TEST(OnlineEstimator, MarginalisationKeepsWhatTheDroppedSamplesSaid) {
  // A short window with its prior against a window over everything: the same smoothed rows
  // to a fraction of the error.
  const Trajectory truth = Motion(20.0);
  const ImuRecording imu = Simulate(truth);
  std::string error;
  auto run = [&](double window_s, Trajectory* rows) {
    OnlineOptions online;
    online.lag_s = 0.5;
    online.window_s = window_s;
    OnlineEstimator estimator(EstimatorOptions::ForSensor("si", true), online);
    ASSERT_TRUE(estimator.Add(imu, rows, &error)) << error;
    ASSERT_TRUE(estimator.Finish(rows, &error)) << error;
  };
  Trajectory short_window, long_window;
  run(0.8, &short_window);
  run(100.0, &long_window);
  ASSERT_EQ(short_window.size(), long_window.size());
  double sum = 0.0;
  for (size_t i = 0; i < short_window.size(); ++i) {
    const double d = short_window.q_world_body[i].angularDistance(long_window.q_world_body[i]);
    sum += d * d;
  }
  EXPECT_LT(std::sqrt(sum / static_cast<double>(short_window.size())) * 180.0 / M_PI, 0.1);
}

TEST(OnlineEstimator, GyroErrorsEstimatedInTheWindowAreCarriedByThePrior) {
  // A gyro that reads 0.8 % high on x and y: theta estimated in the window rides in the
  // marginal prior as nodes leave, and ends where the batch's fit of the whole log does.
  const Trajectory truth = Motion(60.0);
  ImuSimulationOptions simulation;
  simulation.rate_hz = 100.0;
  simulation.gyro_noise_rad_s_sqrt_hz = 0.0005;
  simulation.accel_noise_m_s2_sqrt_hz = 0.005;
  simulation.gyro_error_matrix.diagonal() << 0.008, 0.008, 0.0;
  ImuRecording imu;
  std::string error;
  ASSERT_TRUE(SimulateImu(truth, simulation, &imu, &error)) << error;
  EstimatorOptions options = EstimatorOptions::ForSensor("si", true);
  options.model.gyro_scale_prior_sigma = 0.02;
  auto run = [&](bool estimate, Trajectory* rows, Eigen::Matrix3d* m) {
    OnlineOptions online;
    online.lag_s = 1.0;
    online.estimate_gyro_errors = estimate;
    OnlineEstimator estimator(options, online);
    ASSERT_TRUE(estimator.Add(imu, rows, &error)) << error;
    ASSERT_TRUE(estimator.Finish(rows, &error)) << error;
    *m = estimator.GyroErrorMatrix();
  };
  Trajectory held, estimated;
  Eigen::Matrix3d m_held, m_estimated;
  run(false, &held, &m_held);
  run(true, &estimated, &m_estimated);
  ASSERT_EQ(estimated.size(), imu.size());
  EstimatorResult batch;
  ASSERT_TRUE(EstimateTrajectory(imu, options, &batch, &error)) << error;
  EXPECT_TRUE(m_held.isZero(0.0));
  // What the window and its priors learnt about theta is what the batch learns from the whole
  // log (here little: the motion barely observes the scale; measured 1.86e-4 and 5.89e-4 on both).
  EXPECT_GT(m_estimated.cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LT((m_estimated - batch.gyro_error_matrix).cwiseAbs().maxCoeff(), 2e-5)
      << "online\n" << m_estimated << "\nbatch\n" << batch.gyro_error_matrix;
}

TEST(OnlineEstimator, ARejectedGyroErrorFitIsHeldAtTheDevicesFromThenOn) {
  // A "device calibration" 6 % off in the x scale against a gyro without errors: the window's
  // fit leaves it, the check rejects it, and theta is held at the device's for the rest.
  const Trajectory truth = Motion(40.0);
  const ImuRecording imu = Simulate(truth);
  EstimatorOptions options = EstimatorOptions::ForSensor("si", true);
  options.model.gyro_scale_prior_sigma = 0.05;
  options.model.gyro_noise_rad_s_sqrt_hz = 0.001;  // the simulated gyro's: the scale observed
  options.model.gyro_error_check_mean = {0.06, 0, 0, 0, 0, 0, 0, 0, 0};
  options.model.gyro_error_check_chi2 = 4.0;
  OnlineOptions online;
  online.estimate_gyro_errors = true;
  OnlineEstimator estimator(options, online);
  Trajectory rows;
  std::string error;
  ASSERT_TRUE(estimator.Add(imu, &rows, &error)) << error;
  ASSERT_TRUE(estimator.Finish(&rows, &error)) << error;
  EXPECT_EQ(rows.size(), imu.size());
  EXPECT_EQ(estimator.stats().gyro_error_rejections, 1u);
  EXPECT_GT(estimator.stats().gyro_error_rejected_chi2, 4.0);
  EXPECT_GT(estimator.stats().gyro_error_rejected_at_s, 2.0);
  EXPECT_DOUBLE_EQ(estimator.GyroErrorMatrix()(0, 0), 0.06);
}

TEST(OnlineEstimator, DuplicatesAreDroppedBadSamplesStopIt) {
  OnlineEstimator estimator(EstimatorOptions::ForSensor("si", true), OnlineOptions());
  Trajectory rows;
  std::string error;
  const Eigen::Vector3d still = Eigen::Vector3d::Zero(), up = Eigen::Vector3d::UnitZ();
  ASSERT_TRUE(estimator.Add(0.00, still, up, &rows, &error));
  ASSERT_TRUE(estimator.Add(0.01, still, up, &rows, &error));
  ASSERT_TRUE(estimator.Add(0.01, still, up, &rows, &error));  // duplicate
  EXPECT_EQ(estimator.stats().duplicates_dropped, 1u);
  EXPECT_EQ(rows.size(), 2u);
  double t = 0.0;
  Eigen::Quaterniond q;
  ASSERT_TRUE(estimator.Current(&t, &q));
  EXPECT_EQ(t, 0.01);
  EXPECT_FALSE(estimator.Add(0.005, still, up, &rows, &error));
  EXPECT_NE(error.find("time goes backwards at sample 3"), std::string::npos) << error;
  EXPECT_FALSE(estimator.Add(0.02, still, up, &rows, &error));  // stopped
  EXPECT_EQ(rows.size(), 2u);  // what was emitted stays

  OnlineEstimator nan(EstimatorOptions::ForSensor("si", true), OnlineOptions());
  ASSERT_TRUE(nan.Add(0.0, still, up, &rows, &error));
  EXPECT_FALSE(nan.Add(0.01, Eigen::Vector3d(0, std::nan(""), 0), up, &rows, &error));
  EXPECT_NE(error.find("sample 1 is not finite"), std::string::npos) << error;
}

TEST(OnlineEstimator, RefusesBadOptions) {
  OnlineOptions online;
  online.lag_s = -1.0;
  OnlineEstimator estimator(EstimatorOptions::ForSensor("si", true), online);
  Trajectory rows;
  std::string error;
  EXPECT_FALSE(estimator.Add(0.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), &rows, &error));
  EXPECT_NE(error.find("lag_s"), std::string::npos) << error;

  EstimatorOptions pgd = EstimatorOptions::ForSensor("si", true);
  pgd.solver.backend = Backend::kPgd;
  OnlineEstimator not_ceres(pgd, OnlineOptions());
  EXPECT_FALSE(not_ceres.Add(0.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), &rows, &error));
  EXPECT_NE(error.find("Ceres back-end"), std::string::npos) << error;
}

}  // namespace
}  // namespace orientrack
