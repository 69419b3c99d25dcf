#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "camera/recording_checks.h"
#include "camera/simulator.h"
#include "core/camera_frames.h"
#include "core/recordings.h"
#include "core/units.h"
#include "stitch/quality.h"
#include "stitch/stitcher.h"
#include "stitch/warp.h"

namespace orientrack::stitch {
namespace {

constexpr double kDeg = kPi / 180.0;

// A smooth coloured checkerboard on the sphere (12 x 6 squares of 30 deg), equirectangular,
// continuous across azimuth +-180 deg (which falls mid-square).
cv::Mat CheckerboardWorld(int width) {
  cv::Mat world(width / 2, width, CV_8UC3);
  for (int v = 0; v < world.rows; ++v) {
    for (int u = 0; u < world.cols; ++u) {
      const int square = ((u + world.cols / 24) * 12 / world.cols) % 12 + (v * 6 / world.rows);
      const bool dark = square % 2 == 0;
      const int shade = static_cast<int>(60 * std::cos(2 * kPi * u / world.cols));
      world.at<cv::Vec3b>(v, u) = dark ? cv::Vec3b(40, 120 + shade, 200)
                                       : cv::Vec3b(220, 200, 30 + (v * 180) / world.rows);
    }
  }
  cv::GaussianBlur(world, world, cv::Size(0, 0), 1.5);
  return world;
}

Eigen::Quaterniond YawPitch(double yaw_rad, double pitch_rad) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()));
}

// A full turn in yaw over 10 s, nodding +-20 deg in pitch, sampled at 100 Hz.
Trajectory SweepTrajectory() {
  Trajectory trajectory;
  for (int i = 0; i <= 1000; ++i) {
    const double t_s = 100.0 + i * 0.01;
    trajectory.timestamp_s.push_back(t_s);
    trajectory.q_world_body.push_back(
        YawPitch(-kPi + 2 * kPi * i / 1000.0, 20 * kDeg * std::sin(2 * kPi * i / 250.0)));
  }
  return trajectory;
}

Trajectory FixedTrajectory(const Eigen::Quaterniond& q, double t0_s, double t1_s) {
  Trajectory trajectory;
  trajectory.timestamp_s = {t0_s, t1_s};
  trajectory.q_world_body = {q, q};
  return trajectory;
}

camera::CameraModelOptions SmallCamera() {
  camera::CameraModelOptions camera;
  camera.rows = 120;
  camera.cols = 160;
  return camera;
}

struct RoundTrip {
  cv::Mat world, panorama, reference;
  StitchReport report;
};

// SmallCamera's frames of `world` at 10 Hz along `trajectory`.
void RenderAt10Hz(const cv::Mat& world, const Trajectory& trajectory, CameraRecording* camera) {
  camera::RenderOptions render;
  render.camera = SmallCamera();
  render.rate_hz = 10;
  camera::RenderReport render_report;
  std::string error;
  ASSERT_TRUE(camera::RenderCameraFrames(world, trajectory, render, camera, &render_report, &error))
      << error;
}

void StitchRoundTrip(BlendMode blend, RoundTrip* result) {
  result->world = CheckerboardWorld(1024);
  const Trajectory trajectory = SweepTrajectory();
  CameraRecording camera;
  ASSERT_NO_FATAL_FAILURE(RenderAt10Hz(result->world, trajectory, &camera));
  std::string error;
  StitchOptions options;
  options.camera = SmallCamera();
  options.width_px = 960;  // the camera's pixel size (0.375 deg)
  options.blend = blend;
  ASSERT_TRUE(StitchPanorama(camera, trajectory, options, &result->panorama, &result->report, &error))
      << error;
  const PanoramaGeometry geometry(PanoramaProjection::kEquirectangular, 960, 0);
  ASSERT_TRUE(MakeReferencePanorama(result->world, geometry, &result->reference, &error)) << error;
}

TEST(StitchPanorama, RoundTripReproducesTheWorldForEveryBlend) {
  for (const BlendMode blend : {BlendMode::kAverage, BlendMode::kFeather, BlendMode::kMultiband}) {
    RoundTrip trip;
    StitchRoundTrip(blend, &trip);
    ASSERT_FALSE(trip.panorama.empty());
    EXPECT_EQ(trip.panorama.cols, 960);
    EXPECT_EQ(trip.panorama.rows, 480);
    EXPECT_EQ(trip.report.frames, 101);
    EXPECT_EQ(trip.report.frames_used, 101);
    EXPECT_EQ(trip.report.frames_skipped, 0);
    EXPECT_NEAR(trip.report.megapixels, 101 * 120 * 160 * 1e-6, 1e-9);
    // The sweep covers the whole horizon band.
    EXPECT_GT(trip.report.covered_fraction, 0.4);
    PsnrResult psnr;
    std::string error;
    ASSERT_TRUE(CoveredPsnr(trip.panorama, trip.reference, &psnr, &error)) << error;
    std::printf("%s: %.2f dB\n", BlendModeName(blend), psnr.psnr_db);
    EXPECT_GT(psnr.psnr_db, 40.0) << BlendModeName(blend);
  }
}

// One frame looking at azimuth 180 deg straddles the panorama's left/right edges.
TEST(StitchPanorama, FrameStraddlingAzimuth180HasNoSeamOrGap) {
  const cv::Mat world = CheckerboardWorld(1024);
  const Trajectory trajectory = FixedTrajectory(YawPitch(kPi, 0), 0.0, 1.0);
  camera::RenderOptions render;
  render.camera = SmallCamera();
  render.rate_hz = 1;
  CameraRecording camera;
  camera::RenderReport render_report;
  std::string error;
  ASSERT_TRUE(camera::RenderCameraFrames(world, trajectory, render, &camera, &render_report, &error)) << error;
  for (const BlendMode blend : {BlendMode::kFeather, BlendMode::kMultiband}) {
    StitchOptions options;
    options.camera = SmallCamera();
    options.width_px = 960;
    options.blend = blend;
    cv::Mat panorama;
    StitchReport report;
    ASSERT_TRUE(StitchPanorama(camera, trajectory, options, &panorama, &report, &error)) << error;
    // Horizon row: covered over azimuth 180 +- 29 deg, i.e. columns [0, 77) and [883, 960).
    const int horizon = 240;
    for (int u = 0; u < 77; ++u) {
      EXPECT_EQ(panorama.at<cv::Vec4b>(horizon, u)[3], 255) << "column " << u;
      EXPECT_EQ(panorama.at<cv::Vec4b>(horizon, 959 - u)[3], 255) << "column " << 959 - u;
    }
    EXPECT_EQ(panorama.at<cv::Vec4b>(horizon, 480)[3], 0);
    // Continuity across the seam: the columns beside +-180 deg match the world as well as the
    // frame's other columns do.
    cv::Mat reference;
    ASSERT_TRUE(MakeReferencePanorama(
        world, PanoramaGeometry(PanoramaProjection::kEquirectangular, 960, 0), &reference, &error));
    auto column_error = [&](int u) {
      double sum = 0.0;
      for (int v = horizon - 50; v < horizon + 50; ++v) {
        for (int ch = 0; ch < 3; ++ch) {
          sum += std::fabs(double(panorama.at<cv::Vec4b>(v, u)[ch]) - reference.at<cv::Vec3b>(v, u)[ch]);
        }
      }
      return sum / 300.0;
    };
    double seam_error = 0.0, other_error = 0.0;
    for (const int u : {958, 959, 0, 1}) seam_error += column_error(u) / 4;
    for (int u = 20; u < 60; ++u) other_error += (column_error(u) + column_error(959 - u)) / 80;
    EXPECT_LT(seam_error, 1.5 * other_error + 1.0) << BlendModeName(blend);
    PsnrResult psnr;
    ASSERT_TRUE(CoveredPsnr(panorama, reference, &psnr, &error)) << error;
    EXPECT_GT(psnr.psnr_db, 30.0) << BlendModeName(blend);
  }
}

// Alpha is 255 exactly where a frame's field of view reaches (checked with the double-precision
// camera model, a hair's breadth allowed at the image border).
TEST(StitchPanorama, AlphaMarksExactlyTheCoveredPixels) {
  camera::CameraModelOptions camera_options = SmallCamera();
  const camera::CameraModel model(camera_options);
  const std::vector<Eigen::Quaterniond, Eigen::aligned_allocator<Eigen::Quaterniond>> poses = {
      YawPitch(0.3, 0.2), YawPitch(-2.0, -0.6) * Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX())),
      YawPitch(2.9, -1.3)};  // the last one sees the north pole
  Trajectory trajectory;
  CameraRecording camera = MakeCameraRecording(120, 160, 3);
  camera.source = "synthetic";
  for (size_t k = 0; k < poses.size(); ++k) {
    trajectory.timestamp_s.push_back(static_cast<double>(k));
    trajectory.q_world_body.push_back(poses[k]);
    camera.timestamp_s[k] = static_cast<double>(k);
  }
  std::fill(camera.frames.bytes.begin(), camera.frames.bytes.end(), 128);
  StitchOptions options;
  options.camera = camera_options;
  options.width_px = 480;
  options.blend = BlendMode::kFeather;
  cv::Mat panorama;
  StitchReport report;
  std::string error;
  ASSERT_TRUE(StitchPanorama(camera, trajectory, options, &panorama, &report, &error)) << error;
  const PanoramaGeometry geometry(PanoramaProjection::kEquirectangular, 480, 0);
  int64_t checked = 0, covered = 0;
  for (int v = 0; v < panorama.rows; ++v) {
    for (int u = 0; u < panorama.cols; ++u) {
      const Eigen::Vector3d ray_world = geometry.RayOfPixel(u + 0.5, v + 0.5);
      bool inside = false, borderline = false;
      for (const Eigen::Quaterniond& q : poses) {
        double row = 0, col = 0;
        const bool hit = model.RayToPixel(q.conjugate() * ray_world, &row, &col);
        inside = inside || hit;
        const double distance = std::min({std::fabs(row + 0.5), std::fabs(row - 119.5),
                                          std::fabs(col + 0.5), std::fabs(col - 159.5)});
        if (distance < 1e-3 && (q.conjugate() * ray_world).x() > 0) borderline = true;
      }
      if (borderline) continue;
      ++checked;
      const cv::Vec4b pixel = panorama.at<cv::Vec4b>(v, u);
      ASSERT_EQ(pixel[3], inside ? 255 : 0) << "v " << v << " u " << u;
      if (inside) {
        ++covered;
        EXPECT_EQ(pixel[0], 128);
      } else {
        EXPECT_EQ(pixel[0], 0);
      }
    }
  }
  EXPECT_GT(checked, 480 * 240 - 100);
  EXPECT_GT(covered, 1000);
  // The frame that sees the pole covers the whole top row.
  for (int u = 0; u < 480; ++u) ASSERT_EQ(panorama.at<cv::Vec4b>(0, u)[3], 255) << u;
}

TEST(StitchPanorama, SingleFrameAverageAndFeatherAgree) {
  const cv::Mat world = CheckerboardWorld(512);
  const Trajectory trajectory = FixedTrajectory(YawPitch(1.0, 0.3), 5.0, 6.0);
  camera::RenderOptions render;
  render.camera = SmallCamera();
  render.rate_hz = 1;
  CameraRecording camera;
  camera::RenderReport render_report;
  std::string error;
  ASSERT_TRUE(camera::RenderCameraFrames(world, trajectory, render, &camera, &render_report, &error));
  cv::Mat average, feather;
  StitchReport report;
  StitchOptions options;
  options.camera = SmallCamera();
  options.width_px = 640;
  options.blend = BlendMode::kAverage;
  ASSERT_TRUE(StitchPanorama(camera, trajectory, options, &average, &report, &error)) << error;
  options.blend = BlendMode::kFeather;
  options.num_threads = 1;
  ASSERT_TRUE(StitchPanorama(camera, trajectory, options, &feather, &report, &error)) << error;
  cv::Mat difference;
  cv::absdiff(average, feather, difference);
  double max_difference = 0;
  cv::minMaxLoc(difference.reshape(1), nullptr, &max_difference);
  EXPECT_LE(max_difference, 1.0);
}

TEST(StitchPanorama, FramesOutsideTheTrajectoryAreSkippedAndCounted) {
  CameraRecording camera = MakeCameraRecording(120, 160, 6);
  camera.source = "cam.p";
  camera.timestamp_s = {0.5, 1.0, 1.5, 2.0, 2.5, 3.5};
  const Trajectory trajectory = FixedTrajectory(YawPitch(0, 0), 1.0, 2.0);
  StitchOptions options;
  options.camera = SmallCamera();
  options.width_px = 320;
  cv::Mat panorama;
  StitchReport report;
  std::string error;
  ASSERT_TRUE(StitchPanorama(camera, trajectory, options, &panorama, &report, &error)) << error;
  EXPECT_EQ(report.frames, 6);
  EXPECT_EQ(report.frames_used, 3);
  EXPECT_EQ(report.frames_skipped, 3);
  EXPECT_EQ(report.skipped_frames, (std::vector<int64_t>{0, 4, 5}));
  // None inside at all: an error naming the file.
  camera.timestamp_s = {10, 11, 12, 13, 14, 15};
  EXPECT_FALSE(StitchPanorama(camera, trajectory, options, &panorama, &report, &error));
  EXPECT_NE(error.find("cam.p: none of the 6 frames"), std::string::npos) << error;
}

// Frames whose orientation the caller does not trust (a vision solve's frames_dropped: their
// camera trajectory rows are the gyro's bridge) are left out, so they cannot ghost the panorama.
TEST(StitchPanorama, ExcludedFramesAreLeftOutAndCounted) {
  const cv::Mat world = CheckerboardWorld(1024);
  const Trajectory truth = SweepTrajectory();
  CameraRecording camera;
  ASSERT_NO_FATAL_FAILURE(RenderAt10Hz(world, truth, &camera));
  camera.source = "cam.p";
  std::string error;
  // One row per frame, ten of them 4 deg off in yaw.
  Trajectory per_frame;
  std::vector<int64_t> wrong;
  for (int64_t k = 0; k < camera.NumFrames(); ++k) {
    Eigen::Quaterniond q;
    ASSERT_TRUE(truth.Interpolate(camera.timestamp_s[k], &q));
    if (k >= 40 && k < 50) {
      q = Eigen::Quaterniond(Eigen::AngleAxisd(4 * kDeg, Eigen::Vector3d::UnitZ())) * q;
      wrong.push_back(k);
    }
    per_frame.timestamp_s.push_back(camera.timestamp_s[k]);
    per_frame.q_world_body.push_back(q);
  }
  StitchOptions options;
  options.camera = SmallCamera();
  options.width_px = 960;
  const PanoramaGeometry geometry(PanoramaProjection::kEquirectangular, 960, 0);
  cv::Mat reference;
  ASSERT_TRUE(MakeReferencePanorama(world, geometry, &reference, &error)) << error;
  cv::Mat with_all, without_wrong;
  StitchReport report;
  ASSERT_TRUE(StitchPanorama(camera, per_frame, options, &with_all, &report, &error)) << error;
  EXPECT_EQ(report.frames_used, 101);
  EXPECT_EQ(report.frames_excluded, 0);
  options.excluded_frames = wrong;
  ASSERT_TRUE(StitchPanorama(camera, per_frame, options, &without_wrong, &report, &error)) << error;
  EXPECT_EQ(report.frames_used, 91);
  EXPECT_EQ(report.frames_excluded, 10);
  EXPECT_EQ(report.frames_skipped, 0);
  PsnrResult psnr_all, psnr_without;
  ASSERT_TRUE(CoveredPsnr(with_all, reference, &psnr_all, &error)) << error;
  ASSERT_TRUE(CoveredPsnr(without_wrong, reference, &psnr_without, &error)) << error;
  std::printf("ten frames 4 deg off: %.2f dB stitched, %.2f dB excluded\n", psnr_all.psnr_db,
              psnr_without.psnr_db);
  EXPECT_GT(psnr_without.psnr_db, psnr_all.psnr_db + 3.0);
  EXPECT_GT(psnr_without.psnr_db, 40.0);

  // An index outside the recording is refused, naming it; every frame excluded says so.
  options.excluded_frames = {3, 101};
  EXPECT_FALSE(StitchPanorama(camera, per_frame, options, &without_wrong, &report, &error));
  EXPECT_EQ(error,
            "cam.p: StitchOptions::excluded_frames names frame 101, but the recording has 101 "
            "frames");
  options.excluded_frames.clear();
  for (int64_t k = 0; k < 101; ++k) options.excluded_frames.push_back(k);
  EXPECT_FALSE(StitchPanorama(camera, per_frame, options, &without_wrong, &report, &error));
  EXPECT_EQ(error, "cam.p: all 101 frames are excluded (StitchOptions::excluded_frames)");
}

TEST(StitchPanorama, RejectsWrongFrameSizeTimestampCountAndEmptyRecording) {
  const Trajectory trajectory = FixedTrajectory(YawPitch(0, 0), 0.0, 1.0);
  StitchOptions options;  // the course's 240 x 320 camera
  cv::Mat panorama;
  StitchReport report;
  std::string error;
  CameraRecording small = MakeCameraRecording(120, 160, 2);
  small.source = "cam9.p";
  EXPECT_FALSE(StitchPanorama(small, trajectory, options, &panorama, &report, &error));
  EXPECT_EQ(error,
            "cam9.p: key 'cam': expected frames of 240 x 320 x 3 (rows, cols, RGB, K) for the "
            "camera model, got shape (120, 160, 3, 2)");
  CameraRecording miscounted = MakeCameraRecording(240, 320, 2);
  miscounted.source = "cam9.p";
  miscounted.timestamp_s.push_back(2.0);
  EXPECT_FALSE(StitchPanorama(miscounted, trajectory, options, &panorama, &report, &error));
  EXPECT_EQ(error, "cam9.p: key 'ts': 3 timestamps for 2 frames");
  CameraRecording empty = MakeCameraRecording(240, 320, 0);
  empty.source = "cam9.p";
  EXPECT_FALSE(StitchPanorama(empty, trajectory, options, &panorama, &report, &error));
  EXPECT_NE(error.find("no frames"), std::string::npos) << error;
  EXPECT_TRUE(panorama.empty());
}

TEST(StitchOptions, RejectsBadFieldsNamingThem) {
  StitchOptions options;
  std::string error;
  EXPECT_TRUE(options.IsValid(&error));
  options.width_px = 1001;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "StitchOptions::width_px = 1001: must be even and in [8, 65536]");
  options = StitchOptions();
  options.multiband_num_bands = 0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("multiband_num_bands"), std::string::npos);
  BlendMode mode;
  EXPECT_TRUE(ParseBlendMode("multiband", &mode));
  EXPECT_EQ(mode, BlendMode::kMultiband);
  EXPECT_FALSE(ParseBlendMode("median", &mode));
}

TEST(StitchPanorama, CylindricalProjectionMatchesItsReference) {
  RoundTrip trip;
  trip.world = CheckerboardWorld(1024);
  const Trajectory trajectory = SweepTrajectory();
  camera::RenderOptions render;
  render.camera = SmallCamera();
  render.rate_hz = 5;
  CameraRecording camera;
  camera::RenderReport render_report;
  std::string error;
  ASSERT_TRUE(camera::RenderCameraFrames(trip.world, trajectory, render, &camera, &render_report, &error));
  StitchOptions options;
  options.camera = SmallCamera();
  options.width_px = 960;
  options.projection = PanoramaProjection::kCylindrical;
  options.cylindrical_max_elevation_deg = 50;
  ASSERT_TRUE(StitchPanorama(camera, trajectory, options, &trip.panorama, &trip.report, &error));
  const PanoramaGeometry geometry(PanoramaProjection::kCylindrical, 960, 50 * kDeg);
  EXPECT_EQ(trip.panorama.rows, geometry.height_px());
  ASSERT_TRUE(MakeReferencePanorama(trip.world, geometry, &trip.reference, &error)) << error;
  PsnrResult psnr;
  ASSERT_TRUE(CoveredPsnr(trip.panorama, trip.reference, &psnr, &error)) << error;
  EXPECT_GT(psnr.psnr_db, 28.0);
}

// A panorama that is the world turned by a known rotation (over a band of it): the aligned PSNR
// finds that rotation and scores the panorama as the unturned one scores; an unturned panorama
// gains nothing.
TEST(AlignedCoveredPsnr, FindsTheConstantRotationOfThePanorama) {
  cv::Mat world;
  std::string error;
  ASSERT_TRUE(camera::LoadWorldImage(std::string(ORIENTRACK_SOURCE_DIR) + "/data/indoor_kiara_2k.jpg",
                             &world, &error))
      << error;
  const PanoramaGeometry geometry(PanoramaProjection::kEquirectangular, 1024, 0.0);
  const Eigen::Vector3d turn_deg(0.8, -0.5, 1.7);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(turn_deg.norm() * kPi / 180.0,
                                              turn_deg.normalized()).toRotationMatrix();
  for (const bool turned : {false, true}) {
    SCOPED_TRACE(turned);
    // Pixel (u, v) shows the world's ray R d (or d): rendered through a remap of the photo.
    cv::Mat map_x(geometry.height_px(), geometry.width_px(), CV_32F), map_y = map_x.clone();
    const PanoramaGeometry photo(PanoramaProjection::kEquirectangular, world.cols, 0.0);
    for (int v = 0; v < geometry.height_px(); ++v) {
      for (int u = 0; u < geometry.width_px(); ++u) {
        const Eigen::Vector3d d = geometry.RayOfPixel(u + 0.5, v + 0.5);
        double pu = 0, pv = 0;
        (void)photo.PixelOfRay(turned ? (R * d).eval() : d, &pu, &pv);
        map_x.at<float>(v, u) = static_cast<float>(pu - 0.5);
        map_y.at<float>(v, u) = static_cast<float>(pv - 0.5);
      }
    }
    cv::Mat rgb;
    cv::remap(world, rgb, map_x, map_y, cv::INTER_AREA, cv::BORDER_WRAP);
    cv::Mat panorama(rgb.rows, rgb.cols, CV_8UC4, cv::Scalar(0, 0, 0, 0));
    for (int v = rgb.rows / 4; v < 3 * rgb.rows / 4; ++v) {  // elevations within +-45 deg
      for (int u = 0; u < rgb.cols / 2; ++u) {
        const cv::Vec3b c = rgb.at<cv::Vec3b>(v, u);
        panorama.at<cv::Vec4b>(v, u) = cv::Vec4b(c[0], c[1], c[2], 255);
      }
    }
    cv::Mat reference;
    ASSERT_TRUE(MakeReferencePanorama(world, geometry, &reference, &error)) << error;
    PsnrResult unaligned;
    ASSERT_TRUE(CoveredPsnr(panorama, reference, &unaligned, &error)) << error;
    AlignedPsnrResult aligned;
    ASSERT_TRUE(AlignedCoveredPsnr(panorama, world, geometry, &aligned, &error)) << error;
    EXPECT_EQ(aligned.psnr.covered_pixels, unaligned.covered_pixels);
    EXPECT_GE(aligned.psnr.psnr_db, unaligned.psnr_db);
    if (turned) {
      const Eigen::Vector3d& found_deg = aligned.alignment_rotation_deg;
      EXPECT_LT((found_deg - turn_deg).norm(), 0.05) << found_deg.transpose();
      EXPECT_GT(aligned.psnr.psnr_db, unaligned.psnr_db + 8.0);
      std::printf("turned %.2f deg: PSNR %.2f dB as stitched, %.2f aligned (%d rotations, %.2f s)\n",
                  turn_deg.norm(), unaligned.psnr_db, aligned.psnr.psnr_db, aligned.evaluations,
                  aligned.time_s);
    } else {
      // Nothing to gain (here the panorama is the reference exactly: both infinite).
      EXPECT_FALSE(aligned.psnr.psnr_db > unaligned.psnr_db + 0.3);
      EXPECT_LT(aligned.alignment_rotation_deg.norm(), 0.02);
    }
  }
}

TEST(CoveredPsnr, CountsOnlyCoveredPixels) {
  cv::Mat panorama(4, 4, CV_8UC4, cv::Scalar(10, 10, 10, 0));
  cv::Mat reference(4, 4, CV_8UC3, cv::Scalar(0, 0, 0));
  panorama.at<cv::Vec4b>(1, 1) = cv::Vec4b(3, 3, 3, 255);
  PsnrResult psnr;
  std::string error;
  ASSERT_TRUE(CoveredPsnr(panorama, reference, &psnr, &error)) << error;
  EXPECT_EQ(psnr.covered_pixels, 1);
  EXPECT_DOUBLE_EQ(psnr.mse, 9.0);
  EXPECT_NEAR(psnr.psnr_db, 10 * std::log10(255.0 * 255.0 / 9.0), 1e-9);
  panorama.setTo(cv::Scalar(0, 0, 0, 0));
  EXPECT_FALSE(CoveredPsnr(panorama, reference, &psnr, &error));
}

// Poses that exercise the mapping: level, rolled, steep, looking at either pole, random.
std::vector<Eigen::Quaterniond> MappingTestPoses() {
  std::vector<Eigen::Quaterniond> poses = {
      YawPitch(0.0, 0.0), YawPitch(kPi, 0.0), YawPitch(1.0, 0.6), YawPitch(-2.0, -1.2),
      YawPitch(0.4, 1.45), YawPitch(2.5, -1.5),  // the last two see a pole
      YawPitch(-0.7, 0.3) * Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Eigen::Vector3d::UnitX())),
      YawPitch(3.0, -0.9) * Eigen::Quaterniond(Eigen::AngleAxisd(-1.4, Eigen::Vector3d::UnitX()))};
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int i = 0; i < 6; ++i) {
    poses.push_back(
        Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized());
  }
  return poses;
}

// The interpolated mapping against the exact one, every row of every pose's footprint: the same
// pixels land inside the image, at camera coordinates within 0.05 px (also with keep_outside,
// which keeps and clamps the pixels outside).
TEST(StitchWarp, FastRowMappingAgreesWithTheExactOneWithinFiveHundredthsOfAPixel) {
  camera::CameraModelOptions pinhole;
  pinhole.projection = camera::CameraProjection::kPinhole;
  camera::CameraModelOptions wide;
  wide.hfov_deg = 120;
  wide.vfov_deg = 90;
  for (const camera::CameraModelOptions& camera_options : {camera::CameraModelOptions(), pinhole, wide}) {
    const camera::CameraModel camera(camera_options);
    for (const int width : {480, 1920, 3000}) {
      const PanoramaGeometry geometry(PanoramaProjection::kEquirectangular, width, 0);
      double max_error_px = 0.0;
      int64_t inside = 0;
      for (const Eigen::Quaterniond& q : MappingTestPoses()) {
        const detail::FrameWarp warp = detail::MakeFrameWarp(q, nullptr, camera, geometry);
        detail::RowSamples exact, fast;
        for (int v = warp.footprint.row_begin; v < warp.footprint.row_end; ++v) {
          detail::ForEachSegment(warp.footprint, width, [&](int begin, int end, int) {
            for (const bool keep_outside : {false, true}) {
              detail::MapRowSegment(camera, geometry, warp, v, begin, end, &exact, keep_outside);
              detail::MapRowSegmentFast(camera, geometry, warp, v, begin, end, &fast,
                                        keep_outside);
              ASSERT_EQ(exact.count, fast.count)
                  << "row " << v << " columns " << begin << ".." << end << " width " << width;
              for (int i = 0; i < exact.count; ++i) {
                ASSERT_EQ(exact.index[i], fast.index[i]) << "row " << v << " sample " << i;
                if (keep_outside) {
                  ASSERT_EQ(exact.inside[i], fast.inside[i])
                      << "row " << v << " column " << exact.index[i];
                } else {
                  ++inside;
                }
                max_error_px = std::max({max_error_px,
                                         std::fabs(double(exact.row[i]) - fast.row[i]),
                                         std::fabs(double(exact.col[i]) - fast.col[i])});
              }
            }
          });
        }
      }
      std::printf("%s %dx%d, panorama width %d: %lld pixels inside, max error %.4f px\n",
                  camera::CameraProjectionName(camera_options.projection), camera_options.cols,
                  camera_options.rows, width, static_cast<long long>(inside), max_error_px);
      EXPECT_GT(inside, 0);
      EXPECT_LE(max_error_px, 0.05) << "width " << width;
    }
  }
}

// The fixed-point sampler against the float bilinear sample and FeatherWeight.
TEST(StitchWarp, FixedPointSamplerMatchesBilinearSamplingTimesTheBlendWeight) {
  const int rows = 24, cols = 32;
  std::mt19937 rng(3);
  std::vector<uint8_t> rgb(rows * cols * 3 + 1);
  for (uint8_t& value : rgb) value = static_cast<uint8_t>(rng());
  std::uniform_real_distribution<float> row_of(-0.5f, rows - 0.5f), col_of(-0.5f, cols - 0.5f);
  detail::RowSamples samples;
  const int n = 203;  // not a multiple of 4
  for (int i = 0; i < n; ++i) {
    samples.row.push_back(i < 4 ? (i % 2 ? -0.5f : rows - 0.5f) : row_of(rng));
    samples.col.push_back(i < 4 ? (i / 2 ? -0.5f : cols - 0.5f) : col_of(rng));
    samples.index.push_back(i);
  }
  for (int i = 0; i < 4; ++i) {  // padding that must not be read as samples
    samples.row.push_back(1e9f);
    samples.col.push_back(-1e9f);
    samples.index.push_back(1 << 30);
  }
  samples.count = n;
  for (const bool feather : {false, true}) {
    std::vector<float> accumulator(4 * n, 0.0f);
    detail::AccumulateRowSamples(rgb.data(), rows, cols, samples, feather, accumulator.data());
    for (int i = 0; i < n; ++i) {
      float expected[3];
      detail::SampleBilinear(rgb.data(), rows, cols, samples.row[i], samples.col[i], expected);
      const float w =
          feather ? detail::FeatherWeight(rows, cols, samples.row[i], samples.col[i]) : 1.0f;
      ASSERT_NEAR(accumulator[4 * i + 3], w, 1e-6f * std::max(w, 1.0f)) << i;
      for (int ch = 0; ch < 3; ++ch) {
        // 1/128 px weights: at most 2 px/128 of the steepest (255-level) gradient.
        EXPECT_NEAR(accumulator[4 * i + ch] / w, expected[ch], 2.0f)
            << "sample " << i << " channel " << ch;
      }
    }
  }
}

}  // namespace
}  // namespace orientrack::stitch
