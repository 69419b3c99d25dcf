#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "camera/recording_checks.h"
#include "camera/simulator.h"
#include "core/camera_frames.h"
#include "core/recordings.h"
#include "core/units.h"
#include "io/camera_files.h"

namespace orientrack::stitch {
namespace {


Trajectory IdentityTrajectory(double t0_s, double t1_s) {
  Trajectory trajectory;
  trajectory.timestamp_s = {t0_s, t1_s};
  trajectory.q_world_body = {Eigen::Quaterniond::Identity(), Eigen::Quaterniond::Identity()};
  return trajectory;
}

camera::CameraModelOptions TinyCamera() {
  camera::CameraModelOptions camera;
  camera.rows = 24;
  camera.cols = 32;
  return camera;
}

std::string TempDir() {
  char pattern[] = "/tmp/camera_simulator_test_XXXXXX";
  const char* dir = mkdtemp(pattern);
  return dir == nullptr ? std::string("/tmp") : std::string(dir);
}

uint8_t Pixel(const CameraRecording& camera, int64_t r, int64_t c, int64_t ch, int64_t k) {
  return static_cast<uint8_t>(camera.frames.At({r, c, ch, k}));
}

TEST(RenderCameraFrames, FramesAtRateWithinTheTrajectorySpan) {
  const cv::Mat world(64, 128, CV_8UC3, cv::Scalar(10, 20, 30));
  camera::RenderOptions options;
  options.camera = TinyCamera();
  options.rate_hz = 4;
  CameraRecording camera;
  camera::RenderReport report;
  std::string error;
  ASSERT_TRUE(camera::RenderCameraFrames(world, IdentityTrajectory(100.0, 102.6), options, &camera,
                                 &report, &error))
      << error;
  // t0 + k / rate for k = 0..10 (102.5 <= 102.6 < 102.75).
  ASSERT_EQ(camera.NumFrames(), 11);
  ASSERT_EQ(camera.timestamp_s.size(), 11u);
  for (int k = 0; k < 11; ++k) EXPECT_NEAR(camera.timestamp_s[k], 100.0 + k * 0.25, 1e-12);
  EXPECT_EQ(camera.frames.dtype, DType::kUint8);
  EXPECT_EQ(camera.frames.shape, (std::vector<int64_t>{24, 32, 3, 11}));
  // A uniform world renders uniform frames, RGB order kept.
  EXPECT_EQ(Pixel(camera, 5, 7, 0, 3), 10);
  EXPECT_EQ(Pixel(camera, 5, 7, 1, 3), 20);
  EXPECT_EQ(Pixel(camera, 23, 31, 2, 10), 30);
}

// A red mark at azimuth 0, elevation 0 (the photo's centre) lands at the image centre when the
// camera looks along world x; at yaw +90 deg (looking along +y) it is out of view, and a blue
// mark at azimuth +90 deg is centred instead.
TEST(RenderCameraFrames, WorldDirectionsLandWhereTheConventionSays) {
  cv::Mat world(512, 1024, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::circle(world, cv::Point(512, 256), 6, cv::Scalar(255, 0, 0), cv::FILLED);  // az 0
  cv::circle(world, cv::Point(256, 256), 6, cv::Scalar(0, 0, 255), cv::FILLED);  // az +90 (left)
  camera::RenderOptions options;  // the course's camera
  options.rate_hz = 1;
  Trajectory trajectory = IdentityTrajectory(0.0, 1.0);
  trajectory.q_world_body[1] =
      Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()));
  trajectory.timestamp_s[1] = 1.0;
  CameraRecording camera;
  camera::RenderReport report;
  std::string error;
  ASSERT_TRUE(camera::RenderCameraFrames(world, trajectory, options, &camera, &report, &error)) << error;
  ASSERT_EQ(camera.NumFrames(), 2);
  EXPECT_GT(Pixel(camera, 119, 159, 0, 0), 200);  // red at the centre of frame 0
  EXPECT_LT(Pixel(camera, 119, 159, 2, 0), 50);
  EXPECT_GT(Pixel(camera, 120, 160, 2, 1), 200);  // blue at the centre of frame 1
  EXPECT_LT(Pixel(camera, 120, 160, 0, 1), 50);
  EXPECT_LT(Pixel(camera, 10, 10, 0, 0), 5);      // black elsewhere
}

TEST(RenderCameraFrames, NoiseIsSeededAndHasTheRequestedSpread) {
  const cv::Mat world(128, 256, CV_8UC3, cv::Scalar(128, 128, 128));
  camera::RenderOptions options;
  options.camera = TinyCamera();
  options.camera.rows = 60;
  options.camera.cols = 80;
  options.rate_hz = 2;
  options.noise_std = 3.0;
  options.seed = 7;
  CameraRecording a, b, c;
  camera::RenderReport report;
  std::string error;
  const Trajectory trajectory = IdentityTrajectory(0.0, 2.0);
  ASSERT_TRUE(camera::RenderCameraFrames(world, trajectory, options, &a, &report, &error)) << error;
  options.num_threads = 1;  // the thread count does not change the noise
  ASSERT_TRUE(camera::RenderCameraFrames(world, trajectory, options, &b, &report, &error)) << error;
  options.seed = 8;
  ASSERT_TRUE(camera::RenderCameraFrames(world, trajectory, options, &c, &report, &error)) << error;
  EXPECT_EQ(a.frames.bytes, b.frames.bytes);
  EXPECT_NE(a.frames.bytes, c.frames.bytes);
  double sum = 0, sum_squared = 0;
  for (const uint8_t value : a.frames.bytes) {
    sum += value - 128.0;
    sum_squared += (value - 128.0) * (value - 128.0);
  }
  const double n = static_cast<double>(a.frames.bytes.size());
  EXPECT_NEAR(sum / n, 0.0, 0.05);
  // Rounding to integers adds 1/12 level^2 of variance.
  EXPECT_NEAR(std::sqrt(sum_squared / n), std::sqrt(9.0 + 1.0 / 12), 0.05);
}

TEST(RenderOptions, RejectsBadFieldsNamingThem) {
  camera::RenderOptions options;
  std::string error;
  EXPECT_TRUE(options.IsValid(&error));
  options.rate_hz = 0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "RenderOptions::rate_hz = 0: must be in (0, 10000]");
  options = camera::RenderOptions();
  options.noise_std = -1;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("noise_std"), std::string::npos);
}

TEST(RenderOptions, RejectsBadRigOffsetAndExposureNamingThem) {
  camera::RenderOptions options;
  std::string error;
  options.camera_rotation_deg = Eigen::Vector3d(0.0, 120.0, 160.0);
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error,
            "RenderOptions::camera_rotation_deg = 0,120,160: must be finite with a rotation angle "
            "(its norm) below 180 deg");
  options.camera_rotation_deg = Eigen::Vector3d(std::nan(""), 0.0, 0.0);
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("camera_rotation_deg = nan,0,0"), std::string::npos) << error;
  options.camera_rotation_deg = Eigen::Vector3d(100.0, -100.0, 100.0);  // 173 deg: fine
  EXPECT_TRUE(options.IsValid(&error)) << error;

  options = camera::RenderOptions();
  options.time_offset_s = 10.5;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "RenderOptions::time_offset_s = 10.5: must be finite with |offset| <= 10 s");
  options.time_offset_s = -10.0;
  EXPECT_TRUE(options.IsValid(&error)) << error;
  options.time_offset_s = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(options.IsValid(&error));

  options = camera::RenderOptions();
  options.exposure_s = -0.01;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "RenderOptions::exposure_s = -0.01: must be in [0, 1) s");
  options.rate_hz = 0.5;
  options.exposure_s = 1.0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "RenderOptions::exposure_s = 1: must be in [0, 1) s");
  options.rate_hz = 10.0;
  options.exposure_s = 0.1;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error,
            "RenderOptions::exposure_s = 0.1: must be below the frame period 1 / rate_hz = 0.1 s");
  options.exposure_s = 0.099;
  EXPECT_TRUE(options.IsValid(&error)) << error;
  options.exposure_subviews = -1;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "RenderOptions::exposure_subviews = -1: must be in [0, 1024] (0: automatic)");
}

// A smooth random texture: sharp enough to show a sub-pixel shift, smooth enough that float
// rounding in the rotation matrices cannot change a pixel by more than one level.
// blur_sigma_px = 0: plain noise, one texel about two camera pixels wide.
cv::Mat TexturedWorld(double blur_sigma_px = 1.5) {
  cv::Mat world(512, 1024, CV_8UC3);
  cv::RNG rng(12345);
  rng.fill(world, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
  if (blur_sigma_px > 0.0) cv::GaussianBlur(world, world, cv::Size(0, 0), blur_sigma_px);
  return world;
}

Eigen::Quaterniond YawQuaternion(double yaw_rad) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
}

// Turning at a constant rate about world z: R_world_body(t) = Rz(yaw_rate_rad_s * t). Slerp
// between the two samples is exact for one fixed axis.
Trajectory YawingTrajectory(double yaw_rate_rad_s, double duration_s) {
  Trajectory trajectory;
  trajectory.timestamp_s = {0.0, duration_s};
  trajectory.q_world_body = {YawQuaternion(0.0), YawQuaternion(yaw_rate_rad_s * duration_s)};
  return trajectory;
}

// Largest absolute difference of frame k of a and frame k + shift of b, over all pixels.
int MaxFrameDifference(const CameraRecording& a, int64_t k, const CameraRecording& b,
                       int64_t shift) {
  const int64_t rows = a.frames.shape[0], cols = a.frames.shape[1];
  int largest = 0;
  for (int64_t r = 0; r < rows; ++r) {
    for (int64_t c = 0; c < cols; ++c) {
      for (int64_t ch = 0; ch < 3; ++ch) {
        largest =
            std::max(largest, std::abs(Pixel(a, r, c, ch, k) - Pixel(b, r, c, ch, k + shift)));
      }
    }
  }
  return largest;
}

double MeanFrameDifference(const CameraRecording& a, int64_t k, const CameraRecording& b,
                           int64_t shift) {
  const int64_t rows = a.frames.shape[0], cols = a.frames.shape[1];
  double sum = 0.0;
  for (int64_t r = 0; r < rows; ++r) {
    for (int64_t c = 0; c < cols; ++c) {
      for (int64_t ch = 0; ch < 3; ++ch) {
        sum += std::abs(Pixel(a, r, c, ch, k) - Pixel(b, r, c, ch, k + shift));
      }
    }
  }
  return sum / static_cast<double>(rows * cols * 3);
}

// Mean absolute difference between neighbouring pixels along image columns (horizontal) or
// rows (vertical), green channel, of frame k.
double MeanGradient(const CameraRecording& camera, int64_t k, bool horizontal) {
  const int64_t rows = camera.frames.shape[0], cols = camera.frames.shape[1];
  double sum = 0.0;
  int64_t count = 0;
  for (int64_t r = 0; r + 1 < rows; ++r) {
    for (int64_t c = 0; c + 1 < cols; ++c) {
      sum += std::abs(Pixel(camera, r, c, 1, k) -
                      (horizontal ? Pixel(camera, r, c + 1, 1, k) : Pixel(camera, r + 1, c, 1, k)));
      ++count;
    }
  }
  return sum / static_cast<double>(count);
}

TEST(RenderCameraFrames, RigRotationRendersLikeTheRotatedTrajectory) {
  const cv::Mat world = TexturedWorld();
  Trajectory body;
  body.timestamp_s = {0.0, 1.0, 2.0};
  body.q_world_body = {
      Eigen::Quaterniond::Identity(),
      Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized())),
      Eigen::Quaterniond(Eigen::AngleAxisd(-0.7, Eigen::Vector3d(-2, 1, 0.5).normalized()))};
  const Eigen::Vector3d rig_deg(10.0, -20.0, 35.0);
  const Eigen::Quaterniond q_body_camera(
      Eigen::AngleAxisd(rig_deg.norm() * kPi / 180.0, rig_deg.normalized()));
  Trajectory camera_trajectory = body;
  for (Eigen::Quaterniond& q : camera_trajectory.q_world_body) q = q * q_body_camera;

  camera::RenderOptions options;
  options.camera = TinyCamera();
  options.camera.rows = 60;
  options.camera.cols = 80;
  options.rate_hz = 2;  // frames at the samples and halfway between them
  CameraRecording with_rig, rotated, without_rig;
  camera::RenderReport report;
  std::string error;
  ASSERT_TRUE(camera::RenderCameraFrames(world, camera_trajectory, options, &rotated, &report, &error))
      << error;
  ASSERT_TRUE(camera::RenderCameraFrames(world, body, options, &without_rig, &report, &error)) << error;
  options.camera_rotation_deg = rig_deg;
  ASSERT_TRUE(camera::RenderCameraFrames(world, body, options, &with_rig, &report, &error)) << error;
  ASSERT_EQ(with_rig.NumFrames(), 5);
  ASSERT_EQ(rotated.NumFrames(), 5);
  for (int64_t k = 0; k < 5; ++k) {
    EXPECT_LE(MaxFrameDifference(with_rig, k, rotated, 0), 1) << "frame " << k;
    EXPECT_LT(MeanFrameDifference(with_rig, k, rotated, 0), 0.01) << "frame " << k;
    EXPECT_GT(MeanFrameDifference(with_rig, k, without_rig, 0), 5.0) << "frame " << k;
  }
}

// R_world_camera = R_world_body * R_body_camera: a camera turned +90 deg about the body's z axis
// on a body looking along world x looks along world +y (the blue mark at azimuth +90 deg).
TEST(RenderCameraFrames, RigRotationTurnsTheCameraAgainstTheBody) {
  cv::Mat world(512, 1024, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::circle(world, cv::Point(512, 256), 6, cv::Scalar(255, 0, 0), cv::FILLED);  // az 0
  cv::circle(world, cv::Point(256, 256), 6, cv::Scalar(0, 0, 255), cv::FILLED);  // az +90
  camera::RenderOptions options;
  options.rate_hz = 1;
  options.camera_rotation_deg = Eigen::Vector3d(0.0, 0.0, 90.0);
  CameraRecording camera;
  camera::RenderReport report;
  std::string error;
  ASSERT_TRUE(
      camera::RenderCameraFrames(world, IdentityTrajectory(0.0, 1.0), options, &camera, &report, &error))
      << error;
  EXPECT_GT(Pixel(camera, 120, 160, 2, 0), 200);  // blue at the centre
  EXPECT_LT(Pixel(camera, 120, 160, 0, 0), 50);
}

TEST(RenderCameraFrames, TimeOffsetShiftsTimestampsAndRendersAtTheCaptureInstant) {
  const cv::Mat world = TexturedWorld();
  const Trajectory trajectory = YawingTrajectory(0.8, 3.0);
  camera::RenderOptions options;
  options.camera = TinyCamera();
  options.rate_hz = 3;
  CameraRecording plain, offset;
  camera::RenderReport report;
  std::string error;
  ASSERT_TRUE(camera::RenderCameraFrames(world, trajectory, options, &plain, &report, &error)) << error;
  options.time_offset_s = -0.37;
  ASSERT_TRUE(camera::RenderCameraFrames(world, trajectory, options, &offset, &report, &error)) << error;
  ASSERT_EQ(offset.NumFrames(), plain.NumFrames());
  ASSERT_EQ(offset.NumFrames(), 10);
  for (int64_t k = 0; k < offset.NumFrames(); ++k) {
    EXPECT_EQ(offset.timestamp_s[k], plain.timestamp_s[k] + -0.37) << "frame " << k;
    EXPECT_NEAR(plain.timestamp_s[k], k / 3.0, 1e-12);
  }
  // The same views: rendered where the trajectory was at the capture instant, not at the stamp.
  EXPECT_EQ(offset.frames.bytes, plain.frames.bytes);
}

TEST(RenderCameraFrames, FramesOnlyWhereTheWholeExposureFitsTheSpan) {
  const cv::Mat world(64, 128, CV_8UC3, cv::Scalar(10, 20, 30));
  camera::RenderOptions options;
  options.camera = TinyCamera();
  options.rate_hz = 4;
  options.exposure_s = 0.2;
  CameraRecording camera;
  camera::RenderReport report;
  std::string error;
  ASSERT_TRUE(camera::RenderCameraFrames(world, IdentityTrajectory(100.0, 102.6), options, &camera, &report,
                                 &error))
      << error;
  // Instants 100 + k / 4 with [t - 0.1, t + 0.1] in [100, 102.6]: k = 1 .. 10.
  ASSERT_EQ(camera.NumFrames(), 10);
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(camera.timestamp_s[k], 100.25 + k * 0.25, 1e-12);
  options.rate_hz = 5;
  options.exposure_s = 0.15;
  EXPECT_FALSE(
      camera::RenderCameraFrames(world, IdentityTrajectory(0.0, 0.1), options, &camera, &report, &error));
  EXPECT_EQ(error,
            "trajectory: its span 0.1 s holds no whole exposure of 0.15 s at a frame instant");
}

TEST(RenderCameraFrames, ExposureOfAStillCameraEqualsNoBlur) {
  const cv::Mat world = TexturedWorld();
  const Trajectory still = IdentityTrajectory(0.0, 2.0);
  camera::RenderOptions options;
  options.camera = TinyCamera();
  options.camera.rows = 60;
  options.camera.cols = 80;
  options.rate_hz = 4;
  CameraRecording sharp, exposed, forced;
  camera::RenderReport report;
  std::string error;
  ASSERT_TRUE(camera::RenderCameraFrames(world, still, options, &sharp, &report, &error)) << error;
  options.exposure_s = 0.1;
  ASSERT_TRUE(camera::RenderCameraFrames(world, still, options, &exposed, &report, &error)) << error;
  EXPECT_EQ(report.max_subviews, 1);  // no motion: one view is the exposure's mean
  // The first and last instants (0 and 2 s) have no whole exposure in the span.
  ASSERT_EQ(sharp.NumFrames(), 9);
  ASSERT_EQ(exposed.NumFrames(), 7);
  for (int64_t k = 0; k < 7; ++k) {
    EXPECT_EQ(exposed.timestamp_s[k], sharp.timestamp_s[k + 1]);
    EXPECT_EQ(MaxFrameDifference(exposed, k, sharp, 1), 0) << "frame " << k;
  }
  // Eight identical sub-views: the same image up to float rounding of the mean.
  options.exposure_subviews = 8;
  ASSERT_TRUE(camera::RenderCameraFrames(world, still, options, &forced, &report, &error)) << error;
  EXPECT_EQ(report.max_subviews, 8);
  for (int64_t k = 0; k < 7; ++k) EXPECT_LE(MaxFrameDifference(forced, k, sharp, 1), 1);
}

// The blurred frame equals the mean of sharp frames at the sub-view instants t + e ((i + 0.5) /
// n - 0.5), each rendered as the instant's yaw added by a rig rotation about z (which commutes
// with the trajectory's yaw). Rounding: each sharp frame is rounded, so up to one level apart.
TEST(RenderCameraFrames, ExposureOfATurningCameraIsTheMeanOfItsSubviews) {
  const cv::Mat world = TexturedWorld();
  const double yaw_rate_rad_s = 0.5;
  const Trajectory turning = YawingTrajectory(yaw_rate_rad_s, 2.0);
  camera::RenderOptions options;
  options.camera.rows = 60;  // the course's 60 x 45 deg field of view, at a quarter of the pixels
  options.camera.cols = 80;
  options.rate_hz = 2;
  options.exposure_s = 0.16;
  options.exposure_subviews = 5;
  CameraRecording blurred;
  camera::RenderReport report;
  std::string error;
  ASSERT_TRUE(camera::RenderCameraFrames(world, turning, options, &blurred, &report, &error)) << error;
  ASSERT_EQ(blurred.NumFrames(), 3);  // at 0.5, 1.0, 1.5 s
  std::vector<double> mean(blurred.frames.bytes.size(), 0.0);
  const int n = options.exposure_subviews;
  camera::RenderOptions sharp_options = options;
  sharp_options.exposure_s = 0.0;
  for (int i = 0; i < n; ++i) {
    const double dt_s = options.exposure_s * ((i + 0.5) / n - 0.5);
    sharp_options.camera_rotation_deg = Eigen::Vector3d(0, 0, yaw_rate_rad_s * dt_s * 180.0 / kPi);
    CameraRecording sharp;
    ASSERT_TRUE(camera::RenderCameraFrames(world, turning, sharp_options, &sharp, &report, &error))
        << error;
    ASSERT_EQ(sharp.NumFrames(), 5);  // at 0, 0.5, ..., 2 s
    for (int64_t k = 0; k < 3; ++k) {
      for (int64_t r = 0; r < 60; ++r) {
        for (int64_t c = 0; c < 80; ++c) {
          for (int64_t ch = 0; ch < 3; ++ch) {
            mean[blurred.frames.Offset({r, c, ch, k})] += Pixel(sharp, r, c, ch, k + 1) / double(n);
          }
        }
      }
    }
  }
  double largest = 0.0;
  for (size_t i = 0; i < mean.size(); ++i) {
    largest = std::max(largest, std::abs(blurred.frames.bytes[i] - mean[i]));
  }
  EXPECT_LE(largest, 1.0);
}

// 0.5 rad/s for 40 ms: 0.02 rad, 6.1 px at the course camera's 0.1875 deg pixels (6.6 px at the
// top and bottom rows, where azimuth pixels are cos(22.5 deg) narrower): 14 sub-views. A yaw
// keeps every ray's elevation: bands of constant elevation stay sharp, bands of constant
// azimuth are smeared along the rows.
TEST(RenderCameraFrames, ExposureOfATurningCameraBlursAlongTheMotion) {
  cv::RNG rng(777);
  cv::Mat band_values(1, 1024, CV_8UC3);
  rng.fill(band_values, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
  cv::Mat azimuth_bands, elevation_bands;
  cv::repeat(band_values, 512, 1, azimuth_bands);  // value by column (azimuth) only
  cv::Mat column = band_values.colRange(0, 512).reshape(3, 512).clone();
  cv::repeat(column, 1, 1024, elevation_bands);  // value by row (elevation) only
  const double yaw_rate_rad_s = 0.5;
  const Trajectory turning = YawingTrajectory(yaw_rate_rad_s, 2.0);
  camera::RenderOptions options;
  options.rate_hz = 2;
  CameraRecording sharp_azimuth, sharp_elevation, blurred_azimuth, blurred_elevation;
  camera::RenderReport report;
  std::string error;
  ASSERT_TRUE(camera::RenderCameraFrames(azimuth_bands, turning, options, &sharp_azimuth, &report, &error))
      << error;
  ASSERT_TRUE(
      camera::RenderCameraFrames(elevation_bands, turning, options, &sharp_elevation, &report, &error))
      << error;
  options.exposure_s = 0.04;
  ASSERT_TRUE(
      camera::RenderCameraFrames(elevation_bands, turning, options, &blurred_elevation, &report, &error))
      << error;
  ASSERT_TRUE(
      camera::RenderCameraFrames(azimuth_bands, turning, options, &blurred_azimuth, &report, &error))
      << error;
  const double pixel_rad = 60.0 / 320.0 * kPi / 180.0;
  const int expected_subviews = static_cast<int>(
      std::ceil(yaw_rate_rad_s * 0.04 / (pixel_rad * std::cos(22.5 * kPi / 180.0)) / 0.5));
  EXPECT_EQ(expected_subviews, 14);
  EXPECT_EQ(report.max_subviews, expected_subviews);
  EXPECT_EQ(report.mean_subviews, expected_subviews);
  EXPECT_EQ(report.frames_at_subview_cap, 0);
  ASSERT_EQ(blurred_azimuth.NumFrames(), 3);
  for (int64_t k = 0; k < 3; ++k) {
    EXPECT_LE(MaxFrameDifference(blurred_elevation, k, sharp_elevation, 1), 1) << "frame " << k;
    const double detail_ratio =
        MeanGradient(blurred_azimuth, k, true) / MeanGradient(sharp_azimuth, k + 1, true);
    EXPECT_LT(detail_ratio, 0.5) << "frame " << k;
    EXPECT_GT(MeanFrameDifference(blurred_azimuth, k, sharp_azimuth, 1), 10.0) << "frame " << k;
  }
}

TEST(RenderCameraFrames, RejectsTooShortTrajectory) {
  const cv::Mat world(64, 128, CV_8UC3, cv::Scalar(1, 2, 3));
  Trajectory one;
  one.timestamp_s = {1.0};
  one.q_world_body = {Eigen::Quaterniond::Identity()};
  CameraRecording camera;
  camera::RenderReport report;
  std::string error;
  EXPECT_FALSE(camera::RenderCameraFrames(world, one, camera::RenderOptions(), &camera, &report, &error));
  EXPECT_NE(error.find("at least two samples"), std::string::npos) << error;
}

// Both memory orders and batch sizes (the 16-frame SSE path and the scalar remainder) unpack
// the same pixels as NdArray::At.
TEST(ExtractFrames, MatchesElementAccessInBothMemoryOrders) {
  for (const bool fortran_order : {false, true}) {
    CameraRecording camera = MakeCameraRecording(6, 16, 37);
    camera.frames.fortran_order = fortran_order;
    for (size_t i = 0; i < camera.frames.bytes.size(); ++i) {
      camera.frames.bytes[i] = static_cast<uint8_t>((i * 2654435761u) >> 13);
    }
    for (const int count : {16, 5}) {
      std::vector<std::vector<uint8_t>> buffers(count, std::vector<uint8_t>(6 * 16 * 3));
      std::vector<uint8_t*> destinations;
      for (auto& buffer : buffers) destinations.push_back(buffer.data());
      const int64_t first = 17;
      ExtractFrames(camera.frames, first, destinations, 0, 6);
      for (int j = 0; j < count; ++j) {
        for (int64_t r = 0; r < 6; ++r) {
          for (int64_t c = 0; c < 16; ++c) {
            for (int64_t ch = 0; ch < 3; ++ch) {
              ASSERT_EQ(buffers[j][(r * 16 + c) * 3 + ch], Pixel(camera, r, c, ch, first + j))
                  << "fortran " << fortran_order << " count " << count;
            }
          }
        }
      }
      // And back.
      CameraRecording copy = MakeCameraRecording(6, 16, 37);
      copy.frames.fortran_order = fortran_order;
      std::vector<const uint8_t*> sources(destinations.begin(), destinations.end());
      StoreFrames(sources, first, 0, 6, &copy.frames);
      EXPECT_EQ(Pixel(copy, 3, 9, 1, first + count - 1), Pixel(camera, 3, 9, 1, first + count - 1));
    }
  }
}

TEST(CameraFiles, PickleAndFolderRoundTrip) {
  const cv::Mat world(64, 128, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat textured = world.clone();
  cv::randu(textured, cv::Scalar::all(0), cv::Scalar::all(255));
  camera::RenderOptions options;
  options.camera = TinyCamera();
  options.rate_hz = 3;
  CameraRecording camera;
  camera::RenderReport report;
  std::string error;
  ASSERT_TRUE(camera::RenderCameraFrames(textured, IdentityTrajectory(5.0, 6.0), options, &camera,
                                 &report, &error));
  const std::string dir = TempDir();
  const std::string pickle_path = dir + "/cam.p";
  ASSERT_TRUE(WriteCameraPickle(pickle_path, camera, &error)) << error;
  CameraRecording from_pickle;
  ASSERT_TRUE(LoadCameraFrames(pickle_path, &from_pickle, &error)) << error;
  ASSERT_EQ(from_pickle.NumFrames(), camera.NumFrames());
  EXPECT_EQ(from_pickle.timestamp_s, camera.timestamp_s);
  for (int64_t k = 0; k < camera.NumFrames(); ++k) {
    EXPECT_EQ(Pixel(from_pickle, 3, 4, 2, k), Pixel(camera, 3, 4, 2, k));
    EXPECT_EQ(Pixel(from_pickle, 23, 31, 0, k), Pixel(camera, 23, 31, 0, k));
  }
  const std::string folder = dir + "/frames/";
  ASSERT_TRUE(WriteCameraFolder(folder, camera, &error)) << error;
  CameraRecording from_folder;
  ASSERT_TRUE(LoadCameraFrames(folder, &from_folder, &error)) << error;
  EXPECT_EQ(from_folder.frames.shape, camera.frames.shape);
  ASSERT_EQ(from_folder.timestamp_s.size(), camera.timestamp_s.size());
  for (size_t k = 0; k < camera.timestamp_s.size(); ++k) {
    EXPECT_NEAR(from_folder.timestamp_s[k], camera.timestamp_s[k], 1e-9);
  }
  for (int64_t k = 0; k < camera.NumFrames(); ++k) {
    EXPECT_EQ(Pixel(from_folder, 7, 11, 0, k), Pixel(camera, 7, 11, 0, k));  // RGB kept
    EXPECT_EQ(Pixel(from_folder, 7, 11, 2, k), Pixel(camera, 7, 11, 2, k));
  }
  // A folder with a missing image: an error naming the file.
  ASSERT_EQ(std::remove((folder + "frame_000001.png").c_str()), 0);
  EXPECT_FALSE(LoadCameraFrames(folder, &from_folder, &error));
  EXPECT_NE(error.find("frame_000001.png: cannot read image"), std::string::npos) << error;
  std::system(("rm -rf " + dir).c_str());
}

}  // namespace
}  // namespace orientrack::stitch
