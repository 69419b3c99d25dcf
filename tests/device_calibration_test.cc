// Joint device calibration on synthetic recordings of one device with known gyro errors, and the
// calibration file's schema.
#include "estimator/device_calibration.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/quaternion.h"
#include "core/units.h"
#include "estimator/gyro_error_check.h"
#include "estimator/preintegration.h"
#include "io/json.h"

namespace orientrack {
namespace {

using ::testing::HasSubstr;

struct Synthetic {
  ImuRecording imu;
  QuaternionVector q_world_imu_truth;
};

// The device's gyro errors: scale factors and non-orthogonality, no gyro-accel rotation.
Eigen::Matrix<double, 9, 1> DeviceTheta() {
  Eigen::Matrix<double, 9, 1> theta;
  theta << 0.02, -0.015, 0.01, 0.012, -0.008, 0.006, 0.0, 0.0, 0.0;
  return theta;
}

// 100 Hz, static for the first 2 s, then smooth turning about all axes (its pattern depends on
// `seed`). The gyro reports (I + M(theta)) times the mean rate over (t_i-1, t_i], plus noise.
Synthetic MakeDeviceRecording(const Eigen::Matrix<double, 9, 1>& theta, double duration_s,
                              unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.6, 1.4);
  const Eigen::Vector3d frequency(0.7 * uniform(rng), 0.45 * uniform(rng), 0.3 * uniform(rng));
  const Eigen::Vector3d amplitude(0.9 * uniform(rng), 0.8 * uniform(rng), 0.9 * uniform(rng));
  const Eigen::Matrix3d scale = Eigen::Matrix3d::Identity() + GyroErrorMatrix(theta);
  Synthetic s;
  const double dt_s = 0.01;
  const int n = static_cast<int>(duration_s / dt_s);
  Eigen::Quaterniond q(Eigen::AngleAxisd(0.08, Eigen::Vector3d::UnitX()));
  for (int i = 0; i < n; ++i) {
    const double t = i * dt_s;
    Eigen::Vector3d rate = Eigen::Vector3d::Zero();
    if (i > 0 && t > 2.0) {
      const double tm = t - 0.5 * dt_s;
      rate = Eigen::Vector3d(amplitude.x() * std::sin(frequency.x() * tm),
                             amplitude.y() * (std::cos(frequency.y() * tm) - 1.0),
                             amplitude.z() * std::sin(frequency.z() * tm + seed));
      q = (q * Exp<double>(rate * dt_s)).normalized();
    }
    s.q_world_imu_truth.push_back(q);
    s.imu.timestamp_s.push_back(t);
    s.imu.gyro_rad_s.push_back(scale * rate +
                               0.002 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    s.imu.accel_g.push_back(q.conjugate() * Eigen::Vector3d::UnitZ() +
                            0.003 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
  }
  s.imu.source = "synthetic " + std::to_string(seed);
  return s;
}

double RmsErrorDeg(const Trajectory& estimate, const QuaternionVector& truth) {
  double sum = 0.0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const double e = AngleBetween(estimate.q_world_body[i], truth[i]);
    sum += e * e;
  }
  return kRadToDeg * std::sqrt(sum / static_cast<double>(truth.size()));
}

EstimatorOptions DeviceOptions() {
  EstimatorOptions options;
  options.model.gyro_scale_prior_sigma = 0.05;
  options.model.gyro_misalignment_prior_sigma_rad = 0.05;
  options.model.gyro_rotation_prior_sigma_rad = 0.0;
  return options;
}

TEST(CalibrateDevice, RecoversKnownScaleAndMisalignmentFromRecordingsOfOneDevice) {
  std::vector<Synthetic> synthetic;
  for (unsigned seed = 1; seed <= 3; ++seed) {
    synthetic.push_back(MakeDeviceRecording(DeviceTheta(), 60.0, seed));
  }
  std::vector<DeviceRecording> recordings;
  for (const Synthetic& s : synthetic) {
    recordings.push_back({s.imu.source, &s.imu, DeviceOptions()});
  }
  DeviceCalibration calibration;
  std::vector<EstimatorResult> results;
  std::string error;
  int progress_calls = 0;
  ASSERT_TRUE(CalibrateDevice(recordings, "si", DeviceCalibrationOptions(), &calibration, &results,
                              &error, [&progress_calls](int, double) { ++progress_calls; }))
      << error;
  EXPECT_GT(progress_calls, 0);
  EXPECT_EQ(calibration.sensor, "si");
  ASSERT_EQ(calibration.recordings.size(), 3u);
  EXPECT_EQ(calibration.recordings[2], "synthetic 3");
  const Eigen::Matrix<double, 9, 1> sigma = calibration.GyroErrorSigma();
  constexpr double kToleranceRad = 0.002;
  for (int k = 0; k < 6; ++k) {
    EXPECT_TRUE(calibration.gyro_error_estimated[k]) << "entry " << k;
    EXPECT_NEAR(calibration.gyro_error_theta[k], DeviceTheta()[k], kToleranceRad) << "entry " << k;
    // The recordings observed it far better than the prior; the error is a few sigma at most.
    EXPECT_GT(sigma[k], 0.0) << "entry " << k;
    EXPECT_LT(sigma[k], 0.1 * 0.05) << "entry " << k;
    EXPECT_LT(std::abs(calibration.gyro_error_theta[k] - DeviceTheta()[k]), 5.0 * sigma[k] + 1e-4)
        << "entry " << k;
  }
  for (int k = 6; k < 9; ++k) {  // the rotation was not estimated (prior sigma 0)
    EXPECT_FALSE(calibration.gyro_error_estimated[k]);
    EXPECT_EQ(calibration.gyro_error_theta[k], 0.0);
    EXPECT_EQ(sigma[k], 0.0);
  }
  EXPECT_EQ(calibration.gyro_error_covariance, calibration.gyro_error_covariance.transpose());
  ASSERT_EQ(results.size(), 3u);
  for (size_t r = 0; r < results.size(); ++r) {
    EXPECT_EQ(results[r].gyro_error_theta, results[0].gyro_error_theta);  // one shared block
    EXPECT_LT(RmsErrorDeg(results[r].trajectory, synthetic[r].q_world_imu_truth), 0.3) << r;
  }

  // A recording of the same device the calibration has not seen, solved with the calibration
  // fixed: better than with the gyro errors ignored, and theta leaves the solve.
  const Synthetic held_out = MakeDeviceRecording(DeviceTheta(), 60.0, 7);
  EstimatorOptions ignored = DeviceOptions();
  ignored.model.gyro_scale_prior_sigma = ignored.model.gyro_misalignment_prior_sigma_rad = 0.0;
  EstimatorOptions fixed = DeviceOptions();
  ApplyDeviceCalibration(calibration, DeviceCalibrationMode::kFixed, &fixed);
  EstimatorOptions prior = DeviceOptions();
  ApplyDeviceCalibration(calibration, DeviceCalibrationMode::kPrior, &prior);
  EstimatorResult without, with_fixed, with_prior;
  ASSERT_TRUE(EstimateTrajectory(held_out.imu, ignored, &without, &error)) << error;
  ASSERT_TRUE(EstimateTrajectory(held_out.imu, fixed, &with_fixed, &error)) << error;
  ASSERT_TRUE(EstimateTrajectory(held_out.imu, prior, &with_prior, &error)) << error;
  EXPECT_EQ(with_fixed.gyro_error_theta, calibration.gyro_error_theta);
  const double without_deg = RmsErrorDeg(without.trajectory, held_out.q_world_imu_truth);
  const double fixed_deg = RmsErrorDeg(with_fixed.trajectory, held_out.q_world_imu_truth);
  const double prior_deg = RmsErrorDeg(with_prior.trajectory, held_out.q_world_imu_truth);
  EXPECT_LT(fixed_deg, 0.5 * without_deg);
  EXPECT_LT(prior_deg, 0.5 * without_deg);
  for (int k = 0; k < 6; ++k) {
    EXPECT_NEAR(with_prior.gyro_error_theta[k], calibration.gyro_error_theta[k], 3.0 * sigma[k]);
  }
}

TEST(CalibrateDevice, RejectsAnEmptyListAndTheReportCost) {
  DeviceCalibration calibration;
  std::string error;
  EXPECT_FALSE(CalibrateDevice({}, "si", DeviceCalibrationOptions(), &calibration, nullptr, &error));
  EXPECT_THAT(error, HasSubstr("no recordings"));
  const Synthetic s = MakeDeviceRecording(DeviceTheta(), 5.0, 1);
  EstimatorOptions report = DeviceOptions();
  report.model.cost_model = CostModel::kReport;
  EXPECT_FALSE(CalibrateDevice({{"a.csv", &s.imu, report}}, "si", DeviceCalibrationOptions(),
                               &calibration, nullptr, &error));
  EXPECT_THAT(error, HasSubstr("a.csv: device calibration needs the weighted cost"));
}

DeviceCalibration ExampleCalibration() {
  DeviceCalibration c;
  c.sensor = "broad";
  c.tool_version = "calibrate_imu 0.1.0";
  c.recordings = {"a.mat", "b.mat"};
  c.gyro_error_theta << 0.001, -0.002, 0.003, 0.004, -0.005, 0.006, 0, 0, 0;
  c.gyro_error_estimated = {true, true, true, true, true, true, false, false, false};
  c.gyro_error_prior_sigma << 0.003, 0.003, 0.003, 0.02, 0.02, 0.02, 0, 0, 0;
  c.gyro_error_covariance.topLeftCorner<6, 6>() =
      1e-8 * Eigen::Matrix<double, 6, 6>::Identity() + 1e-9 * Eigen::Matrix<double, 6, 6>::Ones();
  c.accel_error << 0.001, 0, 0, 0.01, 0, 0;
  c.accel_error_estimated = {true, false, false, true, false, false};
  c.accel_error_prior_sigma << 0.01, 0, 0, 0.02, 0, 0;
  c.accel_error_sigma << 1e-4, 0, 0, 2e-4, 0, 0;
  return c;
}

TEST(DeviceCalibrationJson, RoundTripsThroughTheFileText) {
  const DeviceCalibration c = ExampleCalibration();
  nlohmann::ordered_json parsed;
  std::string error;
  ASSERT_TRUE(ParseJsonObject(JsonToText(ToJson(c), false), "device.json", &parsed, &error))
      << error;
  DeviceCalibration back;
  ASSERT_TRUE(FromJson(parsed, &back, &error)) << error;
  EXPECT_EQ(back.sensor, c.sensor);
  EXPECT_EQ(back.tool_version, c.tool_version);
  EXPECT_EQ(back.recordings, c.recordings);
  EXPECT_EQ(back.gyro_error_theta, c.gyro_error_theta);
  EXPECT_EQ(back.gyro_error_estimated, c.gyro_error_estimated);
  EXPECT_EQ(back.gyro_error_prior_sigma, c.gyro_error_prior_sigma);
  EXPECT_EQ(back.gyro_error_covariance, c.gyro_error_covariance);
  EXPECT_EQ(back.accel_error, c.accel_error);
  EXPECT_EQ(back.accel_error_estimated, c.accel_error_estimated);
  EXPECT_EQ(back.accel_error_prior_sigma, c.accel_error_prior_sigma);
  EXPECT_EQ(back.accel_error_sigma, c.accel_error_sigma);
  // The people's keys: sigma and matrix.
  EXPECT_DOUBLE_EQ(parsed["gyro_error_sigma"][0].get<double>(), std::sqrt(1.1e-8));
  EXPECT_DOUBLE_EQ(parsed["gyro_error_matrix"][0][0].get<double>(), 0.001);
}

TEST(DeviceCalibrationJson, BadFieldsGiveOneLineNamingTheKey) {
  const nlohmann::ordered_json good = ToJson(ExampleCalibration());
  struct Case {
    const char* what;
    std::function<void(nlohmann::ordered_json*)> edit;
    const char* message;
  };
  const Case cases[] = {
      {"missing", [](nlohmann::ordered_json* j) { j->erase("gyro_error_theta"); },
       "key 'gyro_error_theta': missing"},
      {"wrong type", [](nlohmann::ordered_json* j) { (*j)["sensor"] = 3; },
       "key 'sensor': expected a string"},
      {"NaN (written as null)", [](nlohmann::ordered_json* j) { (*j)["gyro_error_theta"][3] = nullptr; },
       "key 'gyro_error_theta': element 3: must be finite"},
      {"short", [](nlohmann::ordered_json* j) { (*j)["accel_bias_g"].erase(0); },
       "key 'accel_bias_g': expected 3 numbers, got 2"},
      {"flag type", [](nlohmann::ordered_json* j) { (*j)["gyro_error_estimated"][1] = 1; },
       "key 'gyro_error_estimated': element 1: expected a boolean"},
      {"negative sigma", [](nlohmann::ordered_json* j) { (*j)["accel_error_sigma"][0] = -1.0; },
       "key 'accel_error_sigma': element 0: must be >= 0"},
      {"asymmetric", [](nlohmann::ordered_json* j) { (*j)["gyro_error_covariance"][0][1] = 1.0; },
       "key 'gyro_error_covariance': not symmetric at row 1, column 0"},
      {"value where not estimated",
       [](nlohmann::ordered_json* j) { (*j)["accel_scale_error"][1] = 0.5; },
       "key 'accel_scale_error': element 1: must be 0 where not estimated"},
      {"format", [](nlohmann::ordered_json* j) { (*j)["format"] = "solve summary"; },
       "key 'format': expected \"orientrack device calibration\""},
      {"recordings", [](nlohmann::ordered_json* j) { (*j)["recordings"][0] = 1; },
       "key 'recordings': element 0: expected a string"},
  };
  for (const Case& test_case : cases) {
    nlohmann::ordered_json json = good;
    test_case.edit(&json);
    DeviceCalibration calibration;
    calibration.sensor = "untouched";
    std::string error;
    EXPECT_FALSE(FromJson(json, &calibration, &error)) << test_case.what;
    EXPECT_THAT(error, HasSubstr(test_case.message)) << test_case.what;
    EXPECT_EQ(error.find('\n'), std::string::npos) << test_case.what;
    EXPECT_EQ(calibration.sensor, "untouched") << test_case.what;
  }
}

TEST(ApplyDeviceCalibration, FixedHoldsEveryEntryPriorUsesThePosteriorSigmas) {
  const DeviceCalibration c = ExampleCalibration();
  EstimatorOptions fixed, prior;
  ApplyDeviceCalibration(c, DeviceCalibrationMode::kFixed, &fixed);
  ApplyDeviceCalibration(c, DeviceCalibrationMode::kPrior, &prior);
  ASSERT_EQ(fixed.model.gyro_error_prior_mean.size(), 9u);
  ASSERT_EQ(prior.model.accel_error_prior_sigma.size(), 6u);
  std::string error;
  EXPECT_TRUE(fixed.IsValid(&error)) << error;
  EXPECT_TRUE(prior.IsValid(&error)) << error;
  for (int k = 0; k < 9; ++k) {
    EXPECT_EQ(fixed.model.gyro_error_prior_mean[k], c.gyro_error_theta[k]);
    EXPECT_EQ(fixed.model.gyro_error_prior_sigma[k], 0.0);
    EXPECT_DOUBLE_EQ(prior.model.gyro_error_prior_sigma[k], c.GyroErrorSigma()[k]);
  }
  EXPECT_EQ(prior.model.accel_error_prior_sigma[3], 2e-4);
  EXPECT_EQ(fixed.model.accel_error_prior_mean[3], 0.01);
  EstimatorOptions bad = fixed;
  bad.model.gyro_error_prior_sigma.resize(4);
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("gyro_error_prior_sigma"));
}

}  // namespace
}  // namespace orientrack

namespace orientrack {
namespace {

// Recordings whose own errors scatter about the device's by a known spread, each observed
// through a likelihood of known information: EM recovers the spread (and gives ~0 when every
// recording is the device).
TEST(EstimateGyroErrorSpread, RecoversTheBetweenRecordingSpreadFromLikelihoods) {
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  Eigen::Matrix<double, 9, 1> mean = Eigen::Matrix<double, 9, 1>::Zero();
  mean.head<6>() << 0.01, -0.02, 0.005, 0.001, 0.0, -0.003;
  const double spread = 0.004, noise = 0.002;
  std::array<bool, 9> estimated{};
  for (int k = 0; k < 6; ++k) estimated[k] = true;
  for (const double true_spread : {spread, 0.0}) {
    std::vector<GyroErrorLikelihood> recordings;
    for (int r = 0; r < 400; ++r) {
      GyroErrorLikelihood likelihood;
      for (int k = 0; k < 6; ++k) {
        const double own = mean[k] + true_spread * normal(rng);
        const double observed = own + noise * normal(rng);
        likelihood.information(k, k) = 1.0 / (noise * noise);
        likelihood.information_mean[k] = observed / (noise * noise);
      }
      recordings.push_back(likelihood);
    }
    const Eigen::Matrix<double, 9, 1> estimate = EstimateGyroErrorSpread(recordings, mean, estimated);
    for (int k = 0; k < 6; ++k) {
      EXPECT_NEAR(estimate[k], true_spread, 0.15 * spread) << "entry " << k;
    }
    for (int k = 6; k < 9; ++k) EXPECT_EQ(estimate[k], 0.0);
  }
}

TEST(LikelihoodFromPosterior, DividesThePriorOut) {
  // A scalar per entry: prior N(0, 0.01^2), data N(0.02, 0.005^2): the posterior's information is
  // the sum, its mean the precision-weighted one.
  const double prior = 0.01, data = 0.005, value = 0.02;
  const double information = 1 / (prior * prior) + 1 / (data * data);
  Eigen::Matrix<double, 9, 9> covariance = Eigen::Matrix<double, 9, 9>::Zero();
  Eigen::Matrix<double, 9, 1> mean = Eigen::Matrix<double, 9, 1>::Zero(), sigma = mean;
  covariance(0, 0) = 1 / information;
  mean[0] = value / (data * data) / information;
  sigma[0] = prior;
  const GyroErrorLikelihood likelihood = LikelihoodFromPosterior(mean, covariance, sigma);
  EXPECT_NEAR(likelihood.information(0, 0), 1 / (data * data), 1e-6 / (data * data));
  EXPECT_NEAR(likelihood.information_mean[0] / likelihood.information(0, 0), value, 1e-9);
  EXPECT_EQ(likelihood.information(1, 1), 0.0);  // not fitted
}

TEST(CalibrateDevice, EstimatesASpreadAndTheHierarchicalModeUsesIt) {
  std::vector<Synthetic> synthetic;
  for (unsigned seed = 1; seed <= 3; ++seed) {
    synthetic.push_back(MakeDeviceRecording(DeviceTheta(), 40.0, seed));
  }
  std::vector<DeviceRecording> recordings;
  for (const Synthetic& s : synthetic) recordings.push_back({s.imu.source, &s.imu, DeviceOptions()});
  DeviceCalibration calibration;
  std::string error;
  ASSERT_TRUE(CalibrateDevice(recordings, "si", DeviceCalibrationOptions(), &calibration, nullptr,
                              &error))
      << error;
  // One device: the recordings agree, the spread is far below the prior's 0.05.
  for (int k = 0; k < 6; ++k) {
    EXPECT_GE(calibration.gyro_error_spread[k], 0.0);
    EXPECT_LT(calibration.gyro_error_spread[k], 0.005) << "entry " << k;
  }
  EstimatorOptions options = DeviceOptions();
  calibration.gyro_error_spread[0] = 0.003;
  ApplyDeviceCalibration(calibration, DeviceCalibrationMode::kHierarchical, &options);
  ASSERT_EQ(options.model.gyro_error_prior_sigma.size(), 9u);
  EXPECT_EQ(options.model.gyro_error_prior_sigma[0], 0.003);
  EXPECT_EQ(options.model.gyro_error_prior_mean[0], calibration.gyro_error_theta[0]);
  EXPECT_EQ(options.model.gyro_error_prior_sigma[7], 0.0);  // not estimated: held
  DeviceCalibrationMode mode;
  ASSERT_TRUE(ParseDeviceCalibrationMode("hierarchical", &mode));
  EXPECT_EQ(mode, DeviceCalibrationMode::kHierarchical);
  EXPECT_STREQ(DeviceCalibrationModeName(mode), "hierarchical");

  // The file keeps the spread; a file without the key reads as spread 0; a negative one is refused.
  nlohmann::ordered_json json = ToJson(calibration);
  DeviceCalibration read;
  ASSERT_TRUE(FromJson(json, &read, &error)) << error;
  EXPECT_EQ(read.gyro_error_spread, calibration.gyro_error_spread);
  json.erase("gyro_error_spread");
  ASSERT_TRUE(FromJson(json, &read, &error)) << error;
  EXPECT_TRUE(read.gyro_error_spread.isZero(0.0));
  // The recordings' hashes, one per recording, 64 hex digits.
  json["recording_sha256"] = std::vector<std::string>(read.recordings.size(), std::string(64, 'a'));
  ASSERT_TRUE(FromJson(json, &read, &error)) << error;
  EXPECT_EQ(read.recording_sha256.size(), read.recordings.size());
  json["recording_sha256"] = std::vector<std::string>(read.recordings.size(), "abc");
  EXPECT_FALSE(FromJson(json, &read, &error));
  EXPECT_THAT(error, HasSubstr("key 'recording_sha256': element 0: expected 64 lower-case hex"));
  json["recording_sha256"] = std::vector<std::string>(read.recordings.size() + 1, std::string(64, 'a'));
  EXPECT_FALSE(FromJson(json, &read, &error));
  EXPECT_THAT(error, HasSubstr("one per recording"));
  json.erase("recording_sha256");
  json["gyro_error_spread"] = {0.001, -0.001, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_FALSE(FromJson(json, &read, &error));
  EXPECT_THAT(error, HasSubstr("key 'gyro_error_spread': element 1: must be >= 0"));
}

// The per-log check: a fit far from the given device mean (here a device mean far from the
// truth, so that the log's own data pull away from it) is rejected and theta held there; a
// device mean at the truth keeps the fit.
TEST(GyroErrorCheck, RejectsAFitFarFromTheDeviceAndKeepsOneNearIt) {
  const Synthetic s = MakeDeviceRecording(DeviceTheta(), 60.0, 4);
  std::string error;
  EstimatorOptions near = DeviceOptions();
  const Eigen::Matrix<double, 9, 1> device = DeviceTheta();
  near.model.gyro_error_check_mean.assign(device.data(), device.data() + 9);
  near.model.gyro_error_check_chi2 = 25.0;
  EstimatorResult kept;
  ASSERT_TRUE(EstimateTrajectory(s.imu, near, &kept, &error)) << error;
  EXPECT_EQ(kept.gyro_error_model.model, "fitted");
  EXPECT_TRUE(kept.gyro_error_model.checked);
  EXPECT_EQ(kept.gyro_error_model.fitted_entries, 6);
  EXPECT_LT(kept.gyro_error_model.deviation_chi2, 25.0);

  EstimatorOptions far = near;
  far.model.gyro_error_check_mean.assign(9, 0.0);  // a device without these errors
  EstimatorResult rejected;
  ASSERT_TRUE(EstimateTrajectory(s.imu, far, &rejected, &error)) << error;
  EXPECT_EQ(rejected.gyro_error_model.model, "device");
  EXPECT_GT(rejected.gyro_error_model.deviation_chi2, 25.0);
  EXPECT_THAT(rejected.gyro_error_model.reason, HasSubstr("held at the device's"));
  EXPECT_TRUE(rejected.gyro_error_theta.isZero(0.0));

  // The rejected log's samples: the fit's tilt (the fit is the same whatever the check's mean:
  // `kept`), the heading of the solve with theta held (`held`): their difference has no twist
  // about the world's z axis.
  EXPECT_TRUE(rejected.gyro_error_model.tilt_from_fit);
  EstimatorOptions plain = far;
  plain.model.gyro_error_check_tilt_from_fit = false;
  EstimatorResult held_solve;
  ASSERT_TRUE(EstimateTrajectory(s.imu, plain, &held_solve, &error)) << error;
  EXPECT_FALSE(held_solve.gyro_error_model.tilt_from_fit);
  const Trajectory& held_trajectory = held_solve.trajectory;
  ASSERT_EQ(rejected.trajectory.size(), kept.trajectory.size());
  ASSERT_EQ(rejected.trajectory.size(), held_trajectory.size());
  double tilt_moved = 0.0;
  for (size_t i = 0; i < rejected.trajectory.size(); ++i) {
    const Eigen::Quaterniond& q = rejected.trajectory.q_world_body[i];
    const Eigen::Vector3d up = q.conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_fit =
        kept.trajectory.q_world_body[i].conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_held =
        held_trajectory.q_world_body[i].conjugate() * Eigen::Vector3d::UnitZ();
    ASSERT_LT((up - up_fit).norm(), 1e-9) << i;
    tilt_moved = std::max(tilt_moved, (up_fit - up_held).norm());
    ASSERT_LT(std::abs((q * held_trajectory.q_world_body[i].conjugate()).z()), 1e-9) << i;
  }
  EXPECT_GT(tilt_moved, 1e-6);  // the two solves' tilts differ: the combination is not trivial

  // Held in part: only the entries the check picks stay at the device's (here zero), the
  // others are fitted.
  EstimatorOptions part = far;
  part.model.gyro_error_check_hold_all = false;
  EstimatorResult partial;
  ASSERT_TRUE(EstimateTrajectory(s.imu, part, &partial, &error)) << error;
  EXPECT_EQ(partial.gyro_error_model.deviation_chi2, rejected.gyro_error_model.deviation_chi2);
  ASSERT_EQ(partial.gyro_error_model.model, "partial") << partial.gyro_error_model.reason;
  const std::vector<int>& held = partial.gyro_error_model.held_entries;
  ASSERT_FALSE(held.empty());
  EXPECT_LT(held.size(), 6u);
  EXPECT_EQ(partial.gyro_error_model.fitted_entries, 6 - static_cast<int>(held.size()));
  for (int k = 0; k < 6; ++k) {
    const bool is_held = std::find(held.begin(), held.end(), k) != held.end();
    if (is_held) {
      EXPECT_EQ(partial.gyro_error_theta[k], 0.0) << k;
    } else {
      EXPECT_NE(partial.gyro_error_theta[k], 0.0) << k;
    }
  }

  EstimatorOptions bad = near;
  bad.model.gyro_error_check_mean.assign(3, 0.0);
  EXPECT_FALSE(EstimateTrajectory(s.imu, bad, &rejected, &error));
  EXPECT_THAT(error, HasSubstr("gyro_error_check_mean"));
}

// Orientations that differ by a turn about the world's z axis only: the combination is the
// heading trajectory itself; of different lengths: an error naming both.
TEST(CombineTiltAndHeading, KeepsTheTiltAndTakesTheHeading) {
  Trajectory tilt, heading;
  for (int i = 0; i < 50; ++i) {
    const double t = 0.01 * i;
    tilt.timestamp_s.push_back(t);
    heading.timestamp_s.push_back(t);
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3 + t, Eigen::Vector3d(1, 2, 3).normalized()));
    tilt.q_world_body.push_back(q);
    heading.q_world_body.push_back(Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * t - 0.2,
                                                                        Eigen::Vector3d::UnitZ())) *
                                   q);
  }
  std::string error;
  Trajectory combined;
  ASSERT_TRUE(detail::CombineTiltAndHeading(tilt, heading, &combined, &error)) << error;
  ASSERT_EQ(combined.size(), tilt.size());
  for (size_t i = 0; i < combined.size(); ++i) {
    EXPECT_LT(AngleBetween(combined.q_world_body[i], heading.q_world_body[i]), 1e-9) << i;
  }
  heading.timestamp_s.pop_back();
  heading.q_world_body.pop_back();
  EXPECT_FALSE(detail::CombineTiltAndHeading(tilt, heading, &combined, &error));
  EXPECT_THAT(error, HasSubstr("(50 and 49)"));
}

// The chi2 splits into the held entries' part and the rest's part given them; entries are held
// most deviating first until the rest is within the threshold.
TEST(GyroErrorCheck, HoldsTheDeviatingEntriesFirst) {
  Eigen::Matrix<double, 9, 9> covariance = Eigen::Matrix<double, 9, 9>::Zero();
  Eigen::Matrix<double, 9, 1> sigma;
  sigma << 1e-3, 2e-3, 1e-3, 1e-3, 1e-3, 1e-3, 0, 0, 0;  // entries 6-8 not fitted
  for (int k = 0; k < 9; ++k) covariance(k, k) = sigma[k] * sigma[k];
  covariance(0, 1) = covariance(1, 0) = 0.5 * sigma[0] * sigma[1];
  const Eigen::Matrix<double, 9, 1> device = Eigen::Matrix<double, 9, 1>::Constant(1e-3);
  Eigen::Matrix<double, 9, 1> theta = device;
  theta[4] += 5e-3;   // 5 sigma
  theta[2] += 1.5e-3;  // 1.5 sigma
  theta[7] = 0.3;     // not fitted: not seen

  const detail::GyroErrorCheck kept =
      detail::CheckGyroErrorFit(theta, device, covariance, 30.0, /*hold_all=*/false);
  EXPECT_EQ(kept.entries, (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_NEAR(kept.chi2, 25.0 + 2.25, 1e-9);
  EXPECT_TRUE(kept.held.empty());

  const detail::GyroErrorCheck part =
      detail::CheckGyroErrorFit(theta, device, covariance, 4.0, /*hold_all=*/false);
  EXPECT_EQ(part.held, std::vector<int>{4});
  EXPECT_NEAR(part.chi2_held, 25.0, 1e-9);
  EXPECT_NEAR(part.chi2_rest, 2.25, 1e-9);

  const detail::GyroErrorCheck both =
      detail::CheckGyroErrorFit(theta, device, covariance, 1.0, /*hold_all=*/false);
  EXPECT_EQ(both.held, (std::vector<int>{4, 2}));
  EXPECT_NEAR(both.chi2_rest, 0.0, 1e-9);

  const detail::GyroErrorCheck all =
      detail::CheckGyroErrorFit(theta, device, covariance, 4.0, /*hold_all=*/true);
  EXPECT_EQ(all.held.size(), 6u);
  EXPECT_EQ(all.held.front(), 4);
  EXPECT_EQ(all.chi2_rest, 0.0);
}

}  // namespace
}  // namespace orientrack
