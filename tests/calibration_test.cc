#include "core/calibration.h"
#include "core/units.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "io/load.h"
#include "tests/test_data.h"

namespace orientrack {
namespace {

using ::orientrack::testing::SharedDataPath;
using ::testing::HasSubstr;

constexpr double kRateHz = 100.0;
// ece276a nominal scales.
constexpr double kAccelGPerCount = 3300.0 / 1023.0 / 330.0;  // ADXL335 at 3.3 V
constexpr double kGyroRadSPerCount = 3300.0 / 1023.0 / 3.33 * kPi / 180.0;

// Known biases in file row order [Ax, Ay, Az, Wz, Wx, Wy].
const double kBias[6] = {511.0, 501.0, 510.0, 370.0, 374.0, 376.0};

// Body-frame truth of the synthetic recording: level and still for 2 s, then shaking about body x
// (0.5 rad/s plus a 3 Hz wobble: a constant rate would look static to the detector) with the
// accelerometer around (0.1, -0.2, 0.9) g.
void SyntheticTruth(int k, Eigen::Vector3d* gyro_rad_s, Eigen::Vector3d* accel_g) {
  const double t = k / kRateHz;
  if (t < 2.0) {
    *gyro_rad_s = Eigen::Vector3d::Zero();
    *accel_g = Eigen::Vector3d(0, 0, 1);
    return;
  }
  const double wobble = std::sin(2.0 * kPi * 3.0 * t);
  *gyro_rad_s = Eigen::Vector3d(0.5 + 0.3 * wobble, 0.0, 0.0);
  *accel_g = Eigen::Vector3d(0.1 + 0.05 * wobble, -0.2, 0.9);
}

// Raw ece276a-style counts of SyntheticTruth.
RawImuRecording SyntheticRaw(int samples) {
  RawImuRecording raw;
  raw.source = "raw.p";
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> jitter(-1, 1);  // +-1 count, as the real ADC does
  for (int k = 0; k < samples; ++k) {
    const double t = k / kRateHz;
    Eigen::Vector3d gyro_rad_s, accel_g;
    SyntheticTruth(k, &gyro_rad_s, &accel_g);
    Eigen::Matrix<double, 6, 1> c;
    // Ax and Ay read with the opposite sign.
    c[0] = kBias[0] - accel_g.x() / kAccelGPerCount;
    c[1] = kBias[1] - accel_g.y() / kAccelGPerCount;
    c[2] = kBias[2] + accel_g.z() / kAccelGPerCount;
    c[3] = kBias[3] + gyro_rad_s.z() / kGyroRadSPerCount;
    c[4] = kBias[4] + gyro_rad_s.x() / kGyroRadSPerCount;
    c[5] = kBias[5] + gyro_rad_s.y() / kGyroRadSPerCount;
    for (int row = 0; row < 6; ++row) c[row] = std::round(c[row]) + (k % 7 == 0 ? jitter(rng) : 0);
    raw.timestamp_s.push_back(1296636784.0 + t);
    raw.counts.push_back(c);
  }
  return raw;
}

SensorDescription Ece276a() {
  SensorDescription sensor;
  EXPECT_TRUE(SensorPreset("ece276a", &sensor));
  return sensor;
}

TEST(SensorPreset, Ece276aMapsRowsAndSigns) {
  const SensorDescription sensor = Ece276a();
  EXPECT_EQ(sensor.gyro_row[0], 4);
  EXPECT_EQ(sensor.gyro_row[1], 5);
  EXPECT_EQ(sensor.gyro_row[2], 3);
  EXPECT_EQ(sensor.accel_sign[0], -1.0);
  EXPECT_EQ(sensor.accel_sign[1], -1.0);
  EXPECT_EQ(sensor.accel_sign[2], 1.0);
  EXPECT_NEAR(sensor.AccelScaleGPerCount(), kAccelGPerCount, 1e-15);
  EXPECT_NEAR(sensor.GyroScaleRadSPerCount(), kGyroRadSPerCount, 1e-15);
  std::string error;
  EXPECT_TRUE(sensor.IsValid(&error)) << error;
  SensorDescription unknown;
  EXPECT_FALSE(SensorPreset("mpu9250", &unknown));
}

TEST(SensorDescription, IsValidRejectsRepeatedRows) {
  SensorDescription sensor = Ece276a();
  sensor.gyro_row[2] = 4;
  std::string error;
  EXPECT_FALSE(sensor.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("used twice"));
}

TEST(CalibrateRawImu, RecoversBiasesAndUnitsFromTheStaticPeriod) {
  const RawImuRecording raw = SyntheticRaw(500);
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  ASSERT_TRUE(CalibrateRawImu(raw, Ece276a(), StaticDetectorOptions(), &imu, &report, &error))
      << error;
  EXPECT_EQ(report.sensor, "ece276a");
  EXPECT_EQ(report.static_period.begin, 0u);
  EXPECT_NEAR(report.static_period.duration_s, 2.0, 0.25);
  for (int row : {0, 1, 3, 4, 5}) EXPECT_NEAR(report.bias_counts[row], kBias[row], 0.2) << row;
  // Gravity axis: the static reading is +1 g (102.3 counts, rounded in the synthetic file).
  EXPECT_NEAR(report.bias_counts[2], kBias[2], 0.5);
  EXPECT_NEAR(report.gravity_imu_g.z(), 1.0, 1e-9);
  EXPECT_NEAR(report.gravity_imu_g.head<2>().norm(), 0.0, 1e-9);
  EXPECT_NEAR(report.median_dt_s, 0.01, 1e-7);  // Unix-time timestamps: ~1e-7 s resolution
  ASSERT_EQ(imu.size(), raw.counts.size());
  // While moving (signs of Ax, Ay undone, gyro rows z, x, y mapped to body x, y, z).
  for (int k = 250; k < 500; k += 13) {
    Eigen::Vector3d gyro_rad_s, accel_g;
    SyntheticTruth(k, &gyro_rad_s, &accel_g);
    EXPECT_NEAR((imu.gyro_rad_s[k] - gyro_rad_s).cwiseAbs().maxCoeff(), 0.0,
                1.5 * kGyroRadSPerCount)
        << k;
    EXPECT_NEAR((imu.accel_g[k] - accel_g).cwiseAbs().maxCoeff(), 0.0, 2.0 * kAccelGPerCount) << k;
  }
  // Static-mean gyro bias removed.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t i = report.static_period.begin; i < report.static_period.end; ++i) {
    mean += imu.gyro_rad_s[i];
  }
  EXPECT_NEAR(mean.norm(), 0.0, 1e-9);
}

TEST(CalibrateRawImu, DropsAndCountsDuplicateTimestamps) {
  RawImuRecording raw = SyntheticRaw(400);
  raw.timestamp_s.insert(raw.timestamp_s.begin() + 300, raw.timestamp_s[299]);
  raw.counts.insert(raw.counts.begin() + 300, raw.counts[299]);
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  ASSERT_TRUE(CalibrateRawImu(raw, Ece276a(), StaticDetectorOptions(), &imu, &report, &error))
      << error;
  EXPECT_EQ(report.duplicates_dropped, 1u);
  EXPECT_EQ(report.samples_in, 401u);
  EXPECT_EQ(imu.size(), 400u);
  for (size_t k = 1; k < imu.size(); ++k) EXPECT_GT(imu.timestamp_s[k], imu.timestamp_s[k - 1]);
}

TEST(CalibrateRawImu, TimeGoingBackwardsIsAnError) {
  RawImuRecording raw = SyntheticRaw(400);
  raw.timestamp_s[120] = raw.timestamp_s[0] + 1.234;
  raw.timestamp_s[119] = raw.timestamp_s[0] + 1.240;
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  EXPECT_FALSE(CalibrateRawImu(raw, Ece276a(), StaticDetectorOptions(), &imu, &report, &error));
  EXPECT_EQ(error, "raw.p: key 'ts': time goes backwards at sample 120 (1.234 s after 1.240 s)");
}

TEST(CalibrateRawImu, CountsGapsAndReportsTheLongest) {
  RawImuRecording raw = SyntheticRaw(400);
  for (size_t k = 350; k < raw.timestamp_s.size(); ++k) raw.timestamp_s[k] += 0.5;
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  ASSERT_TRUE(CalibrateRawImu(raw, Ece276a(), StaticDetectorOptions(), &imu, &report, &error))
      << error;
  EXPECT_EQ(report.gaps, 1u);
  EXPECT_NEAR(report.max_gap_s, 0.51, 1e-6);
}

TEST(CalibrateRawImu, NonFiniteSampleIsAnErrorNamingTheSample) {
  RawImuRecording raw = SyntheticRaw(400);
  raw.counts[250][3] = std::nan("");
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  EXPECT_FALSE(CalibrateRawImu(raw, Ece276a(), StaticDetectorOptions(), &imu, &report, &error));
  EXPECT_THAT(error, HasSubstr("raw.p: key 'vals': sample 250, row 3 is not finite"));
}

TEST(CalibrateRawImu, CountsThatAreNotTheSensorsAreAnError) {
  // All-zero counts (a board switched off, a zero-filled file): converted with the course
  // preset's levels the accelerometer reads about 8.5 g; the solve would "converge" anyway.
  RawImuRecording raw = SyntheticRaw(400);
  for (auto& counts : raw.counts) counts.setZero();
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  EXPECT_FALSE(CalibrateRawImu(raw, Ece276a(), StaticDetectorOptions(), &imu, &report, &error));
  EXPECT_THAT(error, HasSubstr("raw.p: key 'vals': median |accel|"));
  EXPECT_THAT(error, HasSubstr("far from 1 g"));
}

TEST(CalibrateRawImu, TooFewSamplesForTheWindowIsAnError) {
  const RawImuRecording raw = SyntheticRaw(10);
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  EXPECT_FALSE(CalibrateRawImu(raw, Ece276a(), StaticDetectorOptions(), &imu, &report, &error));
  EXPECT_THAT(error, HasSubstr("only 10 samples"));
}

TEST(CalibrateSiImu, RemovesStaticMeanGyroAndReportsIt) {
  ImuRecording si;
  si.source = "si.csv";
  const Eigen::Vector3d bias_rad_s(0.01, -0.02, 0.005);
  for (int k = 0; k < 400; ++k) {
    const bool moving = k >= 150;
    si.timestamp_s.push_back(k / kRateHz);
    si.gyro_rad_s.push_back(bias_rad_s + (moving ? Eigen::Vector3d(0, 0, 1.0 + 0.1 * std::sin(k))
                                                 : Eigen::Vector3d::Zero()));
    si.accel_g.push_back(Eigen::Vector3d(0.0, 0.0, 1.0));
  }
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  ASSERT_TRUE(CalibrateSiImu(si, StaticDetectorOptions(), "column 't'", &imu, &report, &error))
      << error;
  EXPECT_EQ(report.sensor, "si");
  EXPECT_NEAR((report.gyro_zero_rate_level_rad_s - bias_rad_s).norm(), 0.0, 1e-12);
  EXPECT_NEAR(imu.gyro_rad_s[100].norm(), 0.0, 1e-12);
  EXPECT_EQ(report.bias_counts, (Eigen::Matrix<double, 6, 1>::Zero()));
  EXPECT_NEAR(report.static_period.duration_s, 1.5, 0.25);
}

// The seed report's Table I (recordings 1-9), in raw counts. Its gyro columns are in body order
// x, y, z = file rows 4, 5, 3 (Wx, Wy, Wz): the data give row 3 ~369.6, row 4 ~373.6,
// row 5 ~375.4, which fits 373-376 / 375-377 / 369-374 only in that order (in file order
// Wz, Wx, Wy the first column would be ~369.6, outside 373-376).
TEST(CalibrateRawImu, BiasesOfTheCourseRecordingsMatchTableI) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  for (int n = 1; n <= 9; ++n) {
    const std::string path = SharedDataPath("ece276a/imuRaw" + std::to_string(n) + ".p");
    ImuRecording imu;
    CalibrationReport report;
    std::string error;
    ASSERT_TRUE(LoadImu(path, "auto", StaticDetectorOptions(), &imu, &report, &error)) << error;
    EXPECT_EQ(report.sensor, "ece276a") << n;
    const auto& b = report.bias_counts;
    EXPECT_GE(b[0], 510.0) << n;  // Ax
    EXPECT_LE(b[0], 513.0) << n;
    EXPECT_GE(b[1], 499.0) << n;  // Ay
    EXPECT_LE(b[1], 503.0) << n;
    EXPECT_GE(b[4], 373.0) << n;  // Wx (row 4)
    EXPECT_LE(b[4], 376.0) << n;
    EXPECT_GE(b[5], 375.0) << n;  // Wy (row 5)
    EXPECT_LE(b[5], 377.0) << n;
    EXPECT_GE(b[3], 369.0) << n;  // Wz (row 3)
    EXPECT_LE(b[3], 374.0) << n;
    EXPECT_GT(report.static_period.duration_s, 1.0) << n;
    EXPECT_NEAR(report.gravity_imu_g.z(), 1.0, 1e-9) << n;
    EXPECT_NEAR(report.median_dt_s, 0.01, 0.001) << n;
  }
}

// A body rocking about x (tilt +-0.6 rad at 0.3 Hz) and slowly about z, with the accelerometer
// seeing gravity turn accordingly: gyro in rad/s, accel in g, 100 Hz, no rest.
ImuRecording RockingSi(double seconds) {
  ImuRecording si;
  si.source = "rocking.csv";
  const double w = 2.0 * kPi * 0.3;
  for (int k = 0; k < static_cast<int>(seconds * kRateHz); ++k) {
    const double t = k / kRateHz;
    const double roll_rad = 0.6 * std::sin(w * t);
    const double roll_rate_rad_s = 0.6 * w * std::cos(w * t);
    si.timestamp_s.push_back(t);
    // Roll about body x only: the body rate is (roll_rate, 0, 0) and gravity in the body is
    // R_x(roll)^T * z = (0, sin(roll), cos(roll)).
    si.gyro_rad_s.push_back(Eigen::Vector3d(roll_rate_rad_s, 0.0, 0.0));
    si.accel_g.push_back(Eigen::Vector3d(0.0, std::sin(roll_rad), std::cos(roll_rad)));
  }
  return si;
}

TEST(CheckSiUnits, AcceptsConsistentRadiansPerSecond) {
  std::string error;
  EXPECT_TRUE(CheckSiUnits(RockingSi(30.0), &error)) << error;
}

TEST(CheckSiUnits, GyroInDegreesPerSecondIsNamed) {
  ImuRecording si = RockingSi(30.0);
  for (Eigen::Vector3d& gyro : si.gyro_rad_s) gyro /= kDegToRad;  // peak 65 deg/s: above 50
  std::string error;
  EXPECT_FALSE(CheckSiUnits(si, &error));
  EXPECT_THAT(error, HasSubstr("rocking.csv: gyro"));
  EXPECT_THAT(error, HasSubstr("deg/s"));
}

TEST(CheckSiUnits, SlowGyroInDegreesPerSecondIsFoundByTheAccelerometer) {
  ImuRecording si = RockingSi(30.0);
  // 0.7 x: peak 45 "rad/s", under the range test; the turn test must see it.
  for (Eigen::Vector3d& gyro : si.gyro_rad_s) gyro *= 0.7 / kDegToRad;
  for (size_t k = 0; k < si.size(); ++k) {
    const double roll_rad = 0.7 * 0.6 * std::sin(2.0 * kPi * 0.3 * si.timestamp_s[k]);
    si.accel_g[k] = Eigen::Vector3d(0.0, std::sin(roll_rad), std::cos(roll_rad));
  }
  std::string error;
  EXPECT_FALSE(CheckSiUnits(si, &error));
  EXPECT_THAT(error, HasSubstr("only when read as deg/s"));
}

TEST(CheckSiUnits, RawCountsReadAsSiAreNamed) {
  ImuRecording si = RockingSi(10.0);
  for (Eigen::Vector3d& accel : si.accel_g) accel = accel * 100.0 / kStandardGravityMS2 + Eigen::Vector3d(50, 50, 50);
  std::string error;
  EXPECT_FALSE(CheckSiUnits(si, &error));
  EXPECT_THAT(error, HasSubstr("raw ADC counts"));
}

TEST(CalibrateSiImu, TimestampsInMillisecondsAreNamed) {
  ImuRecording si = RockingSi(10.0);
  for (double& t : si.timestamp_s) t *= 1000.0;
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  EXPECT_FALSE(CalibrateSiImu(si, StaticDetectorOptions(), "column 't'", &imu, &report, &error));
  EXPECT_THAT(error, HasSubstr("rocking.csv: column 't': median interval 10 s"));
  EXPECT_THAT(error, HasSubstr("milliseconds?"));
}

TEST(CalibrateSiImu, TimestampsInMicrosecondsAreNamed) {
  ImuRecording si = RockingSi(10.0);
  for (double& t : si.timestamp_s) t *= 1e6;
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  EXPECT_FALSE(CalibrateSiImu(si, StaticDetectorOptions(), "column 't'", &imu, &report, &error));
  EXPECT_THAT(error, HasSubstr("microseconds?"));
}

TEST(CalibrateSiImu, LogWithoutRestKeepsTheGyroAsGiven) {
  ImuRecording si = RockingSi(20.0);
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  ASSERT_TRUE(CalibrateSiImu(si, StaticDetectorOptions(), "column 't'", &imu, &report, &error))
      << error;
  EXPECT_FALSE(report.static_period.found);
  EXPECT_EQ(report.gyro_zero_rate_level_rad_s, Eigen::Vector3d::Zero());
  EXPECT_NEAR((imu.gyro_rad_s[7] - si.gyro_rad_s[7]).norm(), 0.0, 1e-15);
}

TEST(CalibrateRawImu, RestAfterMotionGivesTheGyroLevels) {
  // SyntheticTruth moving first: start the log at 2.2 s and append a level rest of 2 s.
  RawImuRecording raw = SyntheticRaw(600);
  RawImuRecording cut;
  cut.source = raw.source;
  for (size_t k = 220; k < raw.counts.size(); ++k) {
    cut.timestamp_s.push_back(raw.timestamp_s[k]);
    cut.counts.push_back(raw.counts[k]);
  }
  for (size_t k = 0; k < 200; ++k) {
    cut.timestamp_s.push_back(cut.timestamp_s.back() + 1.0 / kRateHz);
    cut.counts.push_back(raw.counts[k]);  // the level rest of the synthetic start
  }
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  ASSERT_TRUE(CalibrateRawImu(cut, Ece276a(), StaticDetectorOptions(), &imu, &report, &error))
      << error;
  ASSERT_TRUE(report.static_period.found);
  EXPECT_NEAR(report.static_period.start_s, 3.8, 0.3);
  for (int row = 3; row < 6; ++row) EXPECT_NEAR(report.bias_counts[row], kBias[row], 0.5) << row;
  EXPECT_NEAR(report.bias_counts[0], kBias[0], 0.5);  // level: x, y from the rest too
  EXPECT_NEAR(report.bias_counts[1], kBias[1], 0.5);
}

TEST(CalibrateRawImu, LogWithoutRestUsesThePresetsNominalLevels) {
  RawImuRecording raw = SyntheticRaw(600);
  RawImuRecording moving;
  moving.source = raw.source;
  for (size_t k = 220; k < raw.counts.size(); ++k) {
    moving.timestamp_s.push_back(raw.timestamp_s[k]);
    moving.counts.push_back(raw.counts[k]);
  }
  const SensorDescription sensor = Ece276a();
  ImuRecording imu;
  CalibrationReport report;
  std::string error;
  ASSERT_TRUE(CalibrateRawImu(moving, sensor, StaticDetectorOptions(), &imu, &report, &error))
      << error;
  EXPECT_FALSE(report.static_period.found);
  for (int row = 0; row < 6; ++row) {
    EXPECT_EQ(report.bias_counts[row], sensor.nominal_zero_counts[row]) << row;
  }
}

// No false positive on any shared recording: every one passes CheckSiUnits as calibrated, and
// reading a course recording's gyro as deg/s is caught.
TEST(CheckSiUnits, EverySharedRecordingPassesAndItsDegreesDoNot) {
  ORIENTRACK_REQUIRE_SHARED_DATA();
  std::vector<std::string> paths;
  for (int n : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13}) {
    paths.push_back(SharedDataPath("ece276a/imuRaw" + std::to_string(n) + ".p"));
  }
  for (const char* trial :
       {"02_undisturbed_slow_rotation_B", "03_undisturbed_slow_rotation_C",
        "05_undisturbed_slow_rotation_with_breaks_B", "07_undisturbed_fast_rotation_B",
        "09_undisturbed_fast_rotation_with_breaks_B", "11_undisturbed_slow_translation_B",
        "12_undisturbed_slow_translation_C", "14_undisturbed_slow_translation_with_breaks_B",
        "16_undisturbed_fast_translation_B", "18_undisturbed_fast_translation_with_breaks_B",
        "25_disturbed_tapping_B", "27_disturbed_phone_vibration_B",
        "30_disturbed_stationary_magnet_C", "31_disturbed_stationary_magnet_D"}) {
    paths.push_back(SharedDataPath(std::string("broad/") + trial + ".mat"));
  }
  int caught = 0;
  for (const std::string& path : paths) {
    ImuRecording imu;
    CalibrationReport report;
    std::string error;
    ASSERT_TRUE(LoadImu(path, "auto", StaticDetectorOptions(), &imu, &report, &error)) << error;
    EXPECT_TRUE(CheckSiUnits(imu, &error)) << error;
    for (Eigen::Vector3d& gyro : imu.gyro_rad_s) gyro /= kDegToRad;
    if (!CheckSiUnits(imu, &error)) ++caught;
  }
  EXPECT_EQ(caught, static_cast<int>(paths.size()));
}

}  // namespace
}  // namespace orientrack
