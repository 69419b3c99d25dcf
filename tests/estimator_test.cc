// The estimator on synthetic IMU data made from a known trajectory.
#include "estimator/estimator.h"

#include <cmath>
#include <random>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/quaternion.h"
#include "core/units.h"
#include "estimator/preintegration.h"
#include "estimator/visual_inertial_problem.h"

namespace orientrack {
namespace {

constexpr double kDegPerRad = kRadToDeg;

struct Synthetic {
  ImuRecording imu;
  QuaternionVector q_world_imu_truth;
};

// 100 Hz, `duration_s` long, static for the first 2 s, then smooth turning. Gyro sample i is the
// mean rate over (t_i-1, t_i] (the convention the estimator integrates), plus `bias` and noise.
Synthetic MakeSynthetic(double duration_s, const Eigen::Vector3d& bias_rad_s, double gyro_noise,
                        double accel_noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Synthetic s;
  const double dt_s = 0.01;
  const int n = static_cast<int>(duration_s / dt_s);
  Eigen::Quaterniond q(Eigen::AngleAxisd(0.08, Eigen::Vector3d::UnitX()));
  for (int i = 0; i < n; ++i) {
    const double t = i * dt_s;
    Eigen::Vector3d rate = Eigen::Vector3d::Zero();
    if (i > 0 && t > 2.0) {
      const double tm = t - 0.5 * dt_s;
      rate = Eigen::Vector3d(0.8 * std::sin(0.7 * tm), 0.6 * std::cos(0.45 * tm) - 0.6,
                             0.5 * std::sin(0.3 * tm));
      q = (q * Exp<double>(rate * dt_s)).normalized();
    }
    s.q_world_imu_truth.push_back(q);
    s.imu.timestamp_s.push_back(t);
    s.imu.gyro_rad_s.push_back(rate + bias_rad_s +
                               gyro_noise * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    s.imu.accel_g.push_back(q.conjugate() * Eigen::Vector3d::UnitZ() +
                            accel_noise * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
  }
  s.imu.source = "synthetic";
  return s;
}

double RmsErrorDeg(const Trajectory& estimate, const QuaternionVector& truth) {
  double sum = 0.0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const double e = AngleBetween(estimate.q_world_body[i], truth[i]);
    sum += e * e;
  }
  return kDegPerRad * std::sqrt(sum / static_cast<double>(truth.size()));
}

TEST(EstimateTrajectory, RecoversKnownRotationFromSyntheticImu) {
  // A bias the static-period mean did not remove; the 2 s rest at the start measures it.
  const Synthetic s = MakeSynthetic(40.0, Eigen::Vector3d(0.004, -0.003, 0.002), 0.002, 0.003, 1);
  EstimatorOptions options;
  std::string error;
  EstimatorResult lm, gyro;
  ASSERT_TRUE(EstimateTrajectory(s.imu, options, &lm, &error)) << error;
  options.solver.backend = Backend::kGyro;
  ASSERT_TRUE(EstimateTrajectory(s.imu, options, &gyro, &error)) << error;
  ASSERT_EQ(lm.trajectory.size(), s.imu.size());  // one orientation per sample
  const double lm_deg = RmsErrorDeg(lm.trajectory, s.q_world_imu_truth);
  const double gyro_deg = RmsErrorDeg(gyro.trajectory, s.q_world_imu_truth);
  EXPECT_LT(lm_deg, 0.5);
  EXPECT_GT(gyro_deg, 3.0 * lm_deg);  // the bias makes plain integration drift
  EXPECT_LT(lm.final_cost, lm.initial_cost);
  EXPECT_GT(lm.iterations, 0);
  EXPECT_EQ(lm.iteration_costs.size(), static_cast<size_t>(lm.iterations) + 1);
  // The residual bias is found within the prior's reach.
  ASSERT_FALSE(lm.gyro_bias_knots_rad_s.empty());
  EXPECT_GE(lm.rest_periods, 1u);
  EXPECT_NEAR(lm.gyro_bias_knots_rad_s[0].x(), 0.004, 0.001);
  EXPECT_NEAR(lm.gyro_bias_knots_rad_s[0].y(), -0.003, 0.001);
  EXPECT_NEAR(lm.gyro_bias_knots_rad_s[0].z(), 0.002, 0.001);
}

TEST(EstimateTrajectory, DoglegAndDirectionModelAlsoConverge) {
  const Synthetic s = MakeSynthetic(20.0, Eigen::Vector3d::Zero(), 0.002, 0.01, 2);
  for (const bool dogleg : {false, true}) {
    EstimatorOptions options;
    options.solver.backend = dogleg ? Backend::kCeresDogleg : Backend::kCeresLm;
    options.model.accel_model = dogleg ? AccelModel::kVelocity : AccelModel::kDirection;
    EstimatorResult result;
    std::string error;
    ASSERT_TRUE(EstimateTrajectory(s.imu, options, &result, &error)) << error;
    EXPECT_LT(RmsErrorDeg(result.trajectory, s.q_world_imu_truth), 1.0) << dogleg;
  }
}

TEST(EstimateTrajectory, StopsWhenTheOrientationsNoLongerMove) {
  const Synthetic s = MakeSynthetic(20.0, Eigen::Vector3d(0.003, 0.0, -0.002), 0.002, 0.01, 4);
  EstimatorOptions options;
  options.solver.function_tolerance = 1e-15;
  EstimatorResult coarse, fine;
  std::string error;
  options.solver.orientation_tolerance_rad = 0.5;  // any first step turns the nodes by less
  ASSERT_TRUE(EstimateTrajectory(s.imu, options, &coarse, &error)) << error;
  options.solver.orientation_tolerance_rad = 1e-6;
  ASSERT_TRUE(EstimateTrajectory(s.imu, options, &fine, &error)) << error;
  EXPECT_LE(coarse.iterations, 3);  // the first full step (one rejection at most here)
  EXPECT_GT(fine.iterations, coarse.iterations);
  EXPECT_LE(fine.final_cost, coarse.final_cost);
  EXPECT_LT(RmsErrorDeg(fine.trajectory, s.q_world_imu_truth), 1.0);
}

TEST(EstimateTrajectory, PgdLowersTheCostMonotonicallyWithASmallStep) {
  const Synthetic s = MakeSynthetic(10.0, Eigen::Vector3d(0.01, 0, 0), 0.002, 0.02, 3);
  EstimatorOptions options;
  options.solver.backend = Backend::kPgd;
  options.model.cost_model = CostModel::kReport;
  options.solver.pgd_iterations = 15;
  options.solver.pgd_step = 1e-4;
  EstimatorResult result;
  std::string error;
  ASSERT_TRUE(EstimateTrajectory(s.imu, options, &result, &error)) << error;
  ASSERT_EQ(result.iteration_costs.size(), 16u);
  for (size_t k = 1; k < result.iteration_costs.size(); ++k) {
    EXPECT_LE(result.iteration_costs[k], result.iteration_costs[k - 1]) << "iteration " << k;
  }
  EXPECT_LT(result.final_cost, result.initial_cost);
}

TEST(EstimateTrajectory, StopsWithInterruptedWhenTheCallerCancels) {
  const Synthetic s = MakeSynthetic(10.0, Eigen::Vector3d(0.003, 0, 0), 0.002, 0.01, 5);
  std::string error;
  for (const Backend backend : {Backend::kCeresLm, Backend::kPgd}) {
    EstimatorOptions options;
    options.solver.backend = backend;
    int polls = 0;
    options.solver.cancelled = [&polls] { return ++polls >= 2; };
    EstimatorResult result;
    EXPECT_FALSE(EstimateTrajectory(s.imu, options, &result, &error)) << BackendName(backend);
    EXPECT_EQ(error, "interrupted") << BackendName(backend);
    EXPECT_GE(polls, 2);
  }
}

TEST(EstimateTrajectory, HandlesAGapInTheRecording) {
  Synthetic s = MakeSynthetic(20.0, Eigen::Vector3d::Zero(), 0.002, 0.01, 4);
  // Drop 0.5 s of samples in the middle: the motion term across the gap is relaxed.
  const size_t begin = 1000, end = 1050;
  auto erase = [&](auto* v) { v->erase(v->begin() + begin, v->begin() + end); };
  erase(&s.imu.timestamp_s);
  erase(&s.imu.gyro_rad_s);
  erase(&s.imu.accel_g);
  erase(&s.q_world_imu_truth);
  EstimatorOptions options;
  EstimatorResult result;
  std::string error;
  ASSERT_TRUE(EstimateTrajectory(s.imu, options, &result, &error)) << error;
  EXPECT_EQ(result.trajectory.size(), s.imu.size());
  // Tilt is recovered after the gap; heading may shift there, so compare inclination only.
  double worst_tilt_deg = 0.0;
  for (size_t i = 0; i < s.imu.size(); ++i) {
    const Eigen::Vector3d up_est =
        result.trajectory.q_world_body[i].conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_true = s.q_world_imu_truth[i].conjugate() * Eigen::Vector3d::UnitZ();
    worst_tilt_deg =
        std::max(worst_tilt_deg, kDegPerRad * std::acos(std::min(1.0, up_est.dot(up_true))));
  }
  EXPECT_LT(worst_tilt_deg, 3.0);
}

TEST(DetectGyroDropouts, FindsAFrozenGyroAndNotASteadyTurn) {
  Synthetic s = MakeSynthetic(20.0, Eigen::Vector3d::Zero(), 0.002, 0.003, 7);
  EstimatorOptions options;
  // Smooth turning with slowly varying rates: the gyro agrees with the accelerometer.
  EXPECT_TRUE(DetectGyroDropouts(s.imu, options.model).empty());
  // The course board's failure: the gyro sticks at a non-zero reading for 2 s while the body turns.
  const Synthetic truth = s;
  for (size_t i = 800; i < 1000; ++i) s.imu.gyro_rad_s[i] = Eigen::Vector3d(0.14, 0.13, 0.21);
  const std::vector<SampleRange> dropouts = DetectGyroDropouts(s.imu, options.model);
  ASSERT_EQ(dropouts.size(), 1u);
  EXPECT_EQ(dropouts[0].begin, 800u);
  EXPECT_EQ(dropouts[0].end, 1000u);
  // The estimate bridges the dropout: tilt stays much closer to the truth than when the frozen
  // rate is believed (heading there is lost either way).
  std::vector<std::pair<double, double>> blind_s;
  auto worst_tilt_deg = [&](const EstimatorOptions& o, size_t* dropouts_used) {
    EstimatorResult result;
    std::string error;
    EXPECT_TRUE(EstimateTrajectory(s.imu, o, &result, &error)) << error;
    *dropouts_used = result.gyro_dropouts;
    blind_s = result.blind_intervals_s;
    double worst = 0.0;
    for (size_t i = 0; i < s.imu.size(); ++i) {
      const Eigen::Vector3d up_est =
          result.trajectory.q_world_body[i].conjugate() * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d up_true =
          truth.q_world_imu_truth[i].conjugate() * Eigen::Vector3d::UnitZ();
      worst = std::max(worst, kDegPerRad * std::acos(std::min(1.0, up_est.dot(up_true))));
    }
    return worst;
  };
  size_t used = 0;
  const double handled_deg = worst_tilt_deg(options, &used);
  EXPECT_EQ(used, 1u);
  // Where the gyro was blind: from the sample before the first frozen one to the last.
  ASSERT_EQ(blind_s.size(), 1u);
  EXPECT_DOUBLE_EQ(blind_s[0].first, s.imu.timestamp_s[799]);
  EXPECT_DOUBLE_EQ(blind_s[0].second, s.imu.timestamp_s[999]);
  options.model.detect_gyro_dropouts = false;
  const double believed_deg = worst_tilt_deg(options, &used);
  EXPECT_EQ(used, 0u);
  EXPECT_TRUE(blind_s.empty());
  EXPECT_LT(handled_deg, 10.0);
  EXPECT_LT(2.0 * handled_deg, believed_deg);
}

TEST(GyroErrorBasis, IsOrthonormalAndSplitsScaleNonOrthogonalityAndRotation) {
  const Eigen::Matrix<double, 9, 9>& basis = GyroErrorBasis();
  EXPECT_LT((basis.transpose() * basis - Eigen::Matrix<double, 9, 9>::Identity()).norm(), 1e-12);
  Eigen::Matrix<double, 9, 1> theta = Eigen::Matrix<double, 9, 1>::Zero();
  theta << 0.01, 0.02, 0.03, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0;
  EXPECT_LT(
      (GyroErrorMatrix(theta) - Eigen::Vector3d(0.01, 0.02, 0.03).asDiagonal().toDenseMatrix())
          .norm(),
      1e-15);
  theta.setZero();
  theta[6] = 0.02;  // rotation part, xy: skew
  const Eigen::Matrix3d skew = GyroErrorMatrix(theta);
  EXPECT_NEAR(skew(0, 1), 0.02 * std::sqrt(0.5), 1e-15);
  EXPECT_LT((skew + skew.transpose()).norm(), 1e-15);
  theta.setZero();
  theta[4] = 0.02;  // non-orthogonality, xz: symmetric
  const Eigen::Matrix3d symmetric = GyroErrorMatrix(theta);
  EXPECT_NEAR(symmetric(2, 0), 0.02 * std::sqrt(0.5), 1e-15);
  EXPECT_LT((symmetric - symmetric.transpose()).norm(), 1e-15);
}

// Node segments every `node_spacing_s`, preintegrated without bias.
std::vector<NodeSegment> PreintegratedNodes(const ImuRecording& imu, double node_spacing_s) {
  EstimatorOptions options;
  options.model.node_spacing_s = node_spacing_s;
  std::vector<NodeSegment> nodes = MakeNodeSegments(imu, options.model, {});
  Preintegrate(imu, options.model, std::vector<Eigen::Vector3d>(1, Eigen::Vector3d::Zero()), &nodes);
  return nodes;
}

TEST(Preintegrate, GyroErrorJacobianPredictsTheIntegratedRotation) {
  // The gyro reports (I + M) times the true rate; integrating the corrected rates (I - M) w must
  // agree with dR Exp(J_gyro theta) to first order in theta.
  const Synthetic s = MakeSynthetic(6.0, Eigen::Vector3d::Zero(), 0.0, 0.0, 3);
  const std::vector<NodeSegment> nodes = PreintegratedNodes(s.imu, 1.0);
  Eigen::Matrix<double, 9, 1> theta;
  theta << 0.004, -0.003, 0.002, 0.003, -0.002, 0.001, 0.004, 0.002, -0.003;
  const Eigen::Matrix3d m = GyroErrorMatrix(theta);
  ImuRecording corrected = s.imu;
  for (Eigen::Vector3d& w : corrected.gyro_rad_s) w -= m * w;
  const std::vector<NodeSegment> exact = PreintegratedNodes(corrected, 1.0);
  ASSERT_EQ(nodes.size(), exact.size());
  for (size_t k = 3; k + 1 < nodes.size(); ++k) {  // turning from t = 2 s
    const Eigen::Quaterniond predicted = nodes[k].delta_q * Exp<double>(nodes[k].j_gyro * theta);
    const double change = AngleBetween(nodes[k].delta_q, exact[k].delta_q);
    EXPECT_GT(change, 1e-4) << k;
    EXPECT_LT(AngleBetween(predicted, exact[k].delta_q), 0.02 * change) << k;
  }
}

TEST(Preintegrate, AccelErrorJacobianGivesTheCorrectedVelocityChange) {
  // dv is linear in the samples, so dv + J_accel e must equal dv integrated from the corrected
  // samples a - b - diag(a) s exactly.
  const Synthetic s = MakeSynthetic(6.0, Eigen::Vector3d::Zero(), 0.0, 0.01, 5);
  const std::vector<NodeSegment> nodes = PreintegratedNodes(s.imu, 0.5);
  Eigen::Matrix<double, 6, 1> e;
  e << 0.02, -0.01, 0.03, 0.05, -0.04, 0.02;
  ImuRecording corrected = s.imu;
  for (Eigen::Vector3d& a : corrected.accel_g) {
    a = a - e.head<3>() - a.cwiseProduct(e.tail<3>());
  }
  const std::vector<NodeSegment> exact = PreintegratedNodes(corrected, 0.5);
  ASSERT_EQ(nodes.size(), exact.size());
  for (size_t k = 0; k + 1 < nodes.size(); ++k) {
    const Eigen::Vector3d predicted = nodes[k].delta_v_imu_m_s + nodes[k].j_accel * e;
    EXPECT_GT((nodes[k].delta_v_imu_m_s - exact[k].delta_v_imu_m_s).norm(), 1e-3) << k;
    EXPECT_LT((predicted - exact[k].delta_v_imu_m_s).norm(), 1e-12) << k;
  }
}

TEST(EstimateTrajectory, NanSampleIsAnErrorNamingTheSample) {
  Synthetic s = MakeSynthetic(5.0, Eigen::Vector3d::Zero(), 0.0, 0.0, 5);
  s.imu.gyro_rad_s[123].y() = std::nan("");
  EstimatorResult result;
  std::string error;
  EXPECT_FALSE(EstimateTrajectory(s.imu, EstimatorOptions(), &result, &error));
  EXPECT_NE(error.find("sample 123"), std::string::npos) << error;
}

TEST(EstimateTrajectory, NonIncreasingTimeAndTinyRecordingsAreErrors) {
  Synthetic s = MakeSynthetic(5.0, Eigen::Vector3d::Zero(), 0.0, 0.0, 6);
  s.imu.timestamp_s[200] = s.imu.timestamp_s[199];
  EstimatorResult result;
  std::string error;
  EXPECT_FALSE(EstimateTrajectory(s.imu, EstimatorOptions(), &result, &error));
  EXPECT_NE(error.find("sample 200"), std::string::npos) << error;
  ImuRecording one;
  one.timestamp_s = {0.0};
  one.gyro_rad_s = {Eigen::Vector3d::Zero()};
  one.accel_g = {Eigen::Vector3d::UnitZ()};
  EXPECT_FALSE(EstimateTrajectory(one, EstimatorOptions(), &result, &error));
}

TEST(EstimateTrajectory, AClockJumpOfOverADayIsAnErrorNamingTheSample) {
  // Two samples more than a day apart (kMaxSampleIntervalS) are not one recording: the batch
  // would make a bias knot every 10 s of the jump (a year's: millions).
  Synthetic s = MakeSynthetic(5.0, Eigen::Vector3d::Zero(), 0.0, 0.0, 7);
  for (size_t i = 300; i < s.imu.size(); ++i) s.imu.timestamp_s[i] += 2.0 * 86400.0;
  EstimatorResult result;
  std::string error;
  EXPECT_FALSE(EstimateTrajectory(s.imu, EstimatorOptions(), &result, &error));
  EXPECT_NE(error.find("sample 300"), std::string::npos) << error;
  EXPECT_NE(error.find("more than a day"), std::string::npos) << error;
}

TEST(EstimatorOptions, IsValidNamesFieldValueAndRule) {
  EstimatorOptions options;
  std::string error;
  EXPECT_TRUE(options.IsValid(&error));
  options.model.node_spacing_s = -1;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "ModelOptions::node_spacing_s = -1: must be >= 0");
  EXPECT_FALSE(options.model.IsValid(&error));
  EXPECT_TRUE(options.solver.IsValid(&error));
  options = EstimatorOptions();
  options.model.gyro_noise_rad_s_sqrt_hz = 0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("gyro_noise_rad_s_sqrt_hz"), std::string::npos);
  // The solver controls check themselves, and the options check both parts.
  options = EstimatorOptions();
  options.solver.function_tolerance = std::nan("");
  EXPECT_TRUE(options.model.IsValid(&error));
  EXPECT_FALSE(options.solver.IsValid(&error));
  EXPECT_EQ(error, "SolverControls::function_tolerance = nan: must be finite");
  EXPECT_FALSE(options.IsValid(&error));
  options.solver.function_tolerance = 1e-10;
  options.solver.num_threads = 0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "SolverControls::num_threads = 0: must be in [1, 256]");
}

// Feature tracks of far world directions as a camera on the synthetic body sees them: frames at
// 10 Hz on the camera clock (capture instant + time_offset_s), the camera turned by q_body_camera,
// a 60 deg cone of view, bearing noise sigma_rad, and a fraction of the observations replaced by
// random bearings (outliers).
CameraTracks MakeTracks(const Synthetic& s, const Eigen::Quaterniond& q_body_camera,
                        double time_offset_s, double sigma_rad, double outlier_fraction,
                        unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Trajectory truth;
  truth.timestamp_s = s.imu.timestamp_s;
  truth.q_world_body = s.q_world_imu_truth;
  std::vector<Eigen::Vector3d> directions;
  for (int i = 0; i < 400; ++i) {
    directions.push_back(Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized());
  }
  CameraTracks tracks;
  tracks.num_tracks = static_cast<int>(directions.size());
  tracks.bearing_sigma_rad = sigma_rad;
  for (double t_capture = 0.3; t_capture < s.imu.timestamp_s.back() - 0.3; t_capture += 0.1) {
    Eigen::Quaterniond q_world_body;
    if (!truth.Interpolate(t_capture, &q_world_body)) continue;
    const Eigen::Quaterniond q_world_camera = q_world_body * q_body_camera;
    const int frame = static_cast<int>(tracks.frame_timestamp_s.size());
    tracks.frame_timestamp_s.push_back(t_capture + time_offset_s);
    for (int track = 0; track < tracks.num_tracks; ++track) {
      const Eigen::Vector3d ray = q_world_camera.conjugate() * directions[track];
      if (ray.x() < std::cos(30.0 * kDegToRad)) continue;
      Eigen::Vector3d bearing =
          ray + sigma_rad * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
      if (uniform(rng) < outlier_fraction) {
        bearing = Eigen::Vector3d(1.0, uniform(rng) - 0.5, uniform(rng) - 0.5);
      }
      tracks.observations.push_back({frame, track, bearing.normalized()});
    }
  }
  return tracks;
}

struct CameraRun {
  double imu_only_deg = 0, with_camera_deg = 0, rotation_error_deg = 0, time_offset_error_s = 0;
  CameraSolution camera;
};

CameraRun RunWithCamera(double outlier_fraction) {
  const Synthetic s = MakeSynthetic(30.0, Eigen::Vector3d(0.004, -0.003, 0.002), 0.003, 0.02, 11);
  const Eigen::Quaterniond q_body_camera = Exp<double>(Eigen::Vector3d(2.0, -1.5, 1.0) * kDegToRad);
  const double time_offset_s = 0.035;
  const CameraTracks tracks = MakeTracks(s, q_body_camera, time_offset_s, 1e-3, outlier_fraction, 7);
  // The synthetic gyro has no scale or axis errors: not estimated. (With them estimated, the
  // gyro triad's rotation and R_body_camera trade against each other, and only the accelerometer
  // tells them apart.)
  EstimatorOptions options;
  options.model.gyro_scale_prior_sigma = 0.0;
  options.model.gyro_misalignment_prior_sigma_rad = 0.0;
  options.model.gyro_rotation_prior_sigma_rad = 0.0;
  EstimatorResult imu_only, with_camera;
  CameraRun run;
  std::string error;
  EXPECT_TRUE(EstimateTrajectory(s.imu, options, &imu_only, &error)) << error;
  EXPECT_TRUE(EstimateTrajectoryWithCamera(s.imu, tracks, CameraRigOptions(), options, imu_only,
                                           &with_camera, &run.camera, &error))
      << error;
  run.imu_only_deg = RmsErrorDeg(imu_only.trajectory, s.q_world_imu_truth);
  run.with_camera_deg = RmsErrorDeg(with_camera.trajectory, s.q_world_imu_truth);
  run.rotation_error_deg =
      kDegPerRad * AngleBetween(run.camera.q_body_camera, q_body_camera);
  run.time_offset_error_s = std::abs(run.camera.time_offset_s - time_offset_s);
  return run;
}

TEST(EstimateTrajectoryWithCamera, RecoversTheRigAndBeatsImuOnly) {
  // Limited by the gyro noise the model assumes (0.01 rad/s/sqrt(Hz)): the rig's rotation is
  // read off the gyro's rotation axes against the camera's, between nodes at the frames.
  constexpr double kRigToleranceDeg = 0.4;
  constexpr double kTimeOffsetToleranceS = 0.006;
  const CameraRun run = RunWithCamera(0.0);
  EXPECT_LT(run.rotation_error_deg, kRigToleranceDeg);
  EXPECT_LT(run.time_offset_error_s, kTimeOffsetToleranceS);
  EXPECT_LT(run.with_camera_deg, 0.75 * run.imu_only_deg);
  EXPECT_GT(run.camera.frames_used.size(), 250u);
  EXPECT_EQ(run.camera.camera_trajectory.size(), run.camera.frames_used.size());
  EXPECT_LT(run.camera.bearing_rms_rad, 2e-3);
}

TEST(EstimateTrajectoryWithCamera, OutlierObservationsDoNotMoveTheResult) {
  const CameraRun clean = RunWithCamera(0.0);
  const CameraRun dirty = RunWithCamera(0.2);
  EXPECT_GT(dirty.camera.observations_rejected, 0u);
  EXPECT_LT(dirty.rotation_error_deg, 0.45);
  EXPECT_LT(dirty.time_offset_error_s, 0.006);
  EXPECT_LT(dirty.with_camera_deg, 1.5 * clean.with_camera_deg);
  EXPECT_LT(dirty.with_camera_deg, dirty.imu_only_deg);
}

TEST(EstimateTrajectoryWithCamera, RejectsTracksThatPointOutsideTheFrames) {
  const Synthetic s = MakeSynthetic(5.0, Eigen::Vector3d::Zero(), 0.003, 0.02, 2);
  EstimatorOptions options;
  EstimatorResult imu_only, result;
  CameraSolution camera;
  std::string error;
  ASSERT_TRUE(EstimateTrajectory(s.imu, options, &imu_only, &error)) << error;
  CameraTracks tracks;
  tracks.frame_timestamp_s = {1.0, 1.1};
  tracks.num_tracks = 1;
  tracks.observations = {{0, 0, Eigen::Vector3d::UnitX()}, {2, 0, Eigen::Vector3d::UnitX()}};
  EXPECT_FALSE(EstimateTrajectoryWithCamera(s.imu, tracks, CameraRigOptions(), options, imu_only,
                                            &result, &camera, &error));
  EXPECT_THAT(error, ::testing::HasSubstr("observation 1"));
  CameraRigOptions rig;
  rig.time_offset_sigma_s = 0;
  tracks.observations.pop_back();
  EXPECT_FALSE(EstimateTrajectoryWithCamera(s.imu, tracks, rig, options, imu_only, &result,
                                            &camera, &error));
  EXPECT_THAT(error, ::testing::HasSubstr("CameraRigOptions::time_offset_sigma_s = 0"));
  CameraRigOptions radius;
  radius.refine_initial_trust_region_radius = -1.0;
  EXPECT_FALSE(radius.IsValid(&error));
  EXPECT_EQ(error, "CameraRigOptions::refine_initial_trust_region_radius = -1: must be > 0");
  CameraRigOptions cg;
  cg.max_cg_iterations = 0;
  EXPECT_FALSE(cg.IsValid(&error));
  EXPECT_EQ(error, "CameraRigOptions::max_cg_iterations = 0: must be in [1, 10000]");
}

}  // namespace
}  // namespace orientrack
