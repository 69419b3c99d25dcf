#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/camera_frames.h"
#include "core/recordings.h"
#include "core/units.h"
#include "io/camera_files.h"
#include "stitch/camera_frames.h"
#include "stitch/simulator.h"

namespace orientrack::stitch {
namespace {


Trajectory IdentityTrajectory(double t0_s, double t1_s) {
  Trajectory trajectory;
  trajectory.timestamp_s = {t0_s, t1_s};
  trajectory.q_world_body = {Eigen::Quaterniond::Identity(), Eigen::Quaterniond::Identity()};
  return trajectory;
}

CameraModelOptions TinyCamera() {
  CameraModelOptions camera;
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
  RenderOptions options;
  options.camera = TinyCamera();
  options.rate_hz = 4;
  CameraRecording camera;
  RenderReport report;
  std::string error;
  ASSERT_TRUE(RenderCameraFrames(world, IdentityTrajectory(100.0, 102.6), options, &camera,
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
  RenderOptions options;  // the course's camera
  options.rate_hz = 1;
  Trajectory trajectory = IdentityTrajectory(0.0, 1.0);
  trajectory.q_world_body[1] =
      Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()));
  trajectory.timestamp_s[1] = 1.0;
  CameraRecording camera;
  RenderReport report;
  std::string error;
  ASSERT_TRUE(RenderCameraFrames(world, trajectory, options, &camera, &report, &error)) << error;
  ASSERT_EQ(camera.NumFrames(), 2);
  EXPECT_GT(Pixel(camera, 119, 159, 0, 0), 200);  // red at the centre of frame 0
  EXPECT_LT(Pixel(camera, 119, 159, 2, 0), 50);
  EXPECT_GT(Pixel(camera, 120, 160, 2, 1), 200);  // blue at the centre of frame 1
  EXPECT_LT(Pixel(camera, 120, 160, 0, 1), 50);
  EXPECT_LT(Pixel(camera, 10, 10, 0, 0), 5);      // black elsewhere
}

TEST(RenderCameraFrames, NoiseIsSeededAndHasTheRequestedSpread) {
  const cv::Mat world(128, 256, CV_8UC3, cv::Scalar(128, 128, 128));
  RenderOptions options;
  options.camera = TinyCamera();
  options.camera.rows = 60;
  options.camera.cols = 80;
  options.rate_hz = 2;
  options.noise_std = 3.0;
  options.seed = 7;
  CameraRecording a, b, c;
  RenderReport report;
  std::string error;
  const Trajectory trajectory = IdentityTrajectory(0.0, 2.0);
  ASSERT_TRUE(RenderCameraFrames(world, trajectory, options, &a, &report, &error)) << error;
  options.num_threads = 1;  // the thread count does not change the noise
  ASSERT_TRUE(RenderCameraFrames(world, trajectory, options, &b, &report, &error)) << error;
  options.seed = 8;
  ASSERT_TRUE(RenderCameraFrames(world, trajectory, options, &c, &report, &error)) << error;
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
  RenderOptions options;
  std::string error;
  EXPECT_TRUE(options.IsValid(&error));
  options.rate_hz = 0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "RenderOptions::rate_hz = 0: must be in (0, 10000]");
  options = RenderOptions();
  options.noise_std = -1;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("noise_std"), std::string::npos);
}

TEST(RenderCameraFrames, RejectsTooShortTrajectory) {
  const cv::Mat world(64, 128, CV_8UC3, cv::Scalar(1, 2, 3));
  Trajectory one;
  one.timestamp_s = {1.0};
  one.q_world_body = {Eigen::Quaterniond::Identity()};
  CameraRecording camera;
  RenderReport report;
  std::string error;
  EXPECT_FALSE(RenderCameraFrames(world, one, RenderOptions(), &camera, &report, &error));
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
  RenderOptions options;
  options.camera = TinyCamera();
  options.rate_hz = 3;
  CameraRecording camera;
  RenderReport report;
  std::string error;
  ASSERT_TRUE(RenderCameraFrames(textured, IdentityTrajectory(5.0, 6.0), options, &camera,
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
