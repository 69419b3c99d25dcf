#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "core/calibration.h"

namespace orientrack {
namespace {

using ::testing::HasSubstr;

constexpr double kRateHz = 100.0;

// Static for [static_begin_s, static_end_s), otherwise shaking (rates varying at 2-3 Hz: a
// constant rate has no spread and looks static to a standard-deviation detector); small
// white noise on every channel (0.003 rad/s, 0.003 g: well under the default thresholds).
ImuRecording Synthetic(double duration_s, double static_begin_s, double static_end_s,
                       unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.003);
  ImuRecording imu;
  imu.source = "synthetic";
  const int n = static_cast<int>(std::lround(duration_s * kRateHz));
  for (int k = 0; k < n; ++k) {
    const double t = k / kRateHz;
    Eigen::Vector3d gyro(noise(rng), noise(rng), noise(rng));
    Eigen::Vector3d accel(noise(rng), noise(rng), 1.0 + noise(rng));
    if (t < static_begin_s || t >= static_end_s) {
      gyro += Eigen::Vector3d(0.8 * std::sin(20.0 * t), 0.5 * std::cos(17.0 * t),
                              0.3 * std::sin(13.0 * t));
      accel += Eigen::Vector3d(0.2 * std::sin(15.0 * t), 0.1 * std::cos(11.0 * t), 0.0);
    }
    imu.timestamp_s.push_back(1000.0 + t);
    imu.gyro_rad_s.push_back(gyro);
    imu.accel_g.push_back(accel);
  }
  return imu;
}

TEST(StaticDetector, FindsStaticStartWithinOneWindow) {
  const StaticDetectorOptions options;
  const ImuRecording imu = Synthetic(5.0, 0.0, 1.3);
  StaticPeriod period;
  std::string error;
  ASSERT_TRUE(DetectStaticPeriod(imu, options, &period, &error)) << error;
  EXPECT_EQ(period.begin, 0u);
  const double end_s = period.end / kRateHz;
  EXPECT_NEAR(end_s, 1.3, options.window_s);
  EXPECT_LE(end_s, 1.3 + 1e-9) << "no moving sample may be inside the static period";
  EXPECT_NEAR(period.duration_s, 1.3, options.window_s);
}

TEST(StaticDetector, FindsAStaticPeriodThatStartsAfterSomeMotion) {
  const StaticDetectorOptions options;
  const ImuRecording imu = Synthetic(6.0, 0.6, 2.4);
  StaticPeriod period;
  std::string error;
  ASSERT_TRUE(DetectStaticPeriod(imu, options, &period, &error)) << error;
  EXPECT_NEAR(period.begin / kRateHz, 0.6, options.window_s);
  EXPECT_GE(period.begin / kRateHz, 0.6 - 1e-9);
  EXPECT_NEAR(period.end / kRateHz, 2.4, options.window_s);
}

TEST(StaticDetector, PicksTheLongestOfSeveralStaticRuns) {
  // Static 0-0.7 s, motion, static 1.2-2.9 s (both start within max_start_s = 2 s).
  ImuRecording imu = Synthetic(6.0, 1.2, 2.9);
  const ImuRecording early = Synthetic(6.0, 0.0, 0.7);
  for (size_t k = 0; k < 70; ++k) {
    imu.gyro_rad_s[k] = early.gyro_rad_s[k];
    imu.accel_g[k] = early.accel_g[k];
  }
  StaticPeriod period;
  std::string error;
  ASSERT_TRUE(DetectStaticPeriod(imu, StaticDetectorOptions(), &period, &error)) << error;
  EXPECT_NEAR(period.begin / kRateHz, 1.2, 0.25);
  EXPECT_NEAR(period.duration_s, 1.7, 0.25);
}

TEST(StaticDetector, ShortStaticPeriodIsAnError) {
  const ImuRecording imu = Synthetic(5.0, 0.0, 0.35);
  StaticPeriod period;
  std::string error;
  EXPECT_FALSE(DetectStaticPeriod(imu, StaticDetectorOptions(), &period, &error));
  EXPECT_THAT(error, HasSubstr("synthetic: no static period of at least 0.5 s"));
  EXPECT_THAT(error, HasSubstr("longest: 0.3"));
}

TEST(StaticDetector, AlwaysMovingIsAnErrorNamingTheThresholds) {
  const ImuRecording imu = Synthetic(5.0, 10.0, 10.0);
  StaticPeriod period;
  std::string error;
  EXPECT_FALSE(DetectStaticPeriod(imu, StaticDetectorOptions(), &period, &error));
  EXPECT_THAT(error, HasSubstr("no static period starting in the first 2 s"));
  EXPECT_THAT(error, HasSubstr("gyro std < 0.02 rad/s"));
}

TEST(StaticDetector, StaticPeriodStartingTooLateIsNotTaken) {
  const ImuRecording imu = Synthetic(8.0, 3.0, 6.0);
  StaticPeriod period;
  std::string error;
  EXPECT_FALSE(DetectStaticPeriod(imu, StaticDetectorOptions(), &period, &error));
  StaticDetectorOptions late;
  late.max_start_s = 4.0;
  ASSERT_TRUE(DetectStaticPeriod(imu, late, &period, &error)) << error;
  EXPECT_NEAR(period.begin / kRateHz, 3.0, late.window_s);
}

TEST(StaticDetector, FewerSamplesThanOneWindowIsAnError) {
  const ImuRecording imu = Synthetic(0.1, 0.0, 1.0);
  StaticPeriod period;
  std::string error;
  EXPECT_FALSE(DetectStaticPeriod(imu, StaticDetectorOptions(), &period, &error));
  EXPECT_THAT(error, HasSubstr("only 10 samples; the static detector's 0.25 s window needs 25"));
}

TEST(StaticDetectorOptions, IsValidNamesFieldAndValue) {
  StaticDetectorOptions options;
  std::string error;
  EXPECT_TRUE(options.IsValid(&error));
  options.window_s = -1.0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "StaticDetectorOptions::window_s = -1: must be > 0");
  options = StaticDetectorOptions();
  options.max_accel_std_g = std::nan("");
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("max_accel_std_g = nan"));
}

}  // namespace
}  // namespace orientrack
