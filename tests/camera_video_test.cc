// Video files as camera recordings: written and read back, decoded a batch at a time in any
// order, and every way a video and its timestamp file can disagree.
#include "io/camera_video.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "camera/recording_checks.h"
#include "camera/simulator.h"
#include "core/camera_frames.h"
#include "io/camera_files.h"

namespace orientrack {
namespace {

std::string TempDir() {
  char pattern[] = "/tmp/camera_video_test_XXXXXX";
  const char* dir = mkdtemp(pattern);
  return dir == nullptr ? std::string("/tmp") : std::string(dir);
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

// 20 frames of a random texture turning about z, 48 x 64 pixels, at 10 Hz.
CameraRecording TexturedFrames() {
  cv::Mat world(256, 512, CV_8UC3);
  cv::randu(world, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::GaussianBlur(world, world, cv::Size(0, 0), 4.0);  // JPEG keeps smooth images close
  Trajectory turn;
  for (int k = 0; k <= 20; ++k) {
    turn.timestamp_s.push_back(100.0 + 0.1 * k);
    turn.q_world_body.push_back(Eigen::Quaterniond(Eigen::AngleAxisd(0.05 * k, Eigen::Vector3d::UnitZ())));
  }
  camera::RenderOptions options;
  options.camera.rows = 48;
  options.camera.cols = 64;
  options.rate_hz = 10;
  CameraRecording camera;
  camera::RenderReport report;
  std::string error;
  EXPECT_TRUE(camera::RenderCameraFrames(world, turn, options, &camera, &report, &error)) << error;
  return camera;
}

double MeanAbsDifference(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  double sum = 0.0;
  for (size_t i = 0; i < a.size(); ++i) sum += std::abs(static_cast<int>(a[i]) - b[i]);
  return sum / static_cast<double>(a.size());
}

class CameraVideo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir();
    frames_ = TexturedFrames();
    ASSERT_GT(frames_.NumFrames(), 10);
  }
  void TearDown() override { std::system(("rm -rf " + dir_).c_str()); }

  std::string dir_;
  CameraRecording frames_;
};

TEST_F(CameraVideo, WrittenAndReadBackFrameByFrameInAnyOrder) {
  const std::string video = dir_ + "/clip.avi", timestamps = dir_ + "/clip.csv";
  std::string error;
  ASSERT_TRUE(WriteCameraVideo(video, timestamps, frames_, &error)) << error;
  CameraRecording camera;
  ASSERT_TRUE(LoadCameraFrames(video, timestamps, &camera, &error)) << error;
  ASSERT_NE(camera.decoder, nullptr);
  EXPECT_TRUE(camera.frames.bytes.empty());  // the pixels stay in the file
  EXPECT_EQ(camera.frames.shape, frames_.frames.shape);
  ASSERT_EQ(camera.timestamp_s.size(), frames_.timestamp_s.size());
  for (size_t k = 0; k < camera.timestamp_s.size(); ++k) {
    EXPECT_NEAR(camera.timestamp_s[k], frames_.timestamp_s[k], 1e-9);
  }
  const camera::CameraModel model(camera::CameraModelOptions{});
  camera::CameraModelOptions options;
  ASSERT_TRUE(camera::CameraModelForRecording(camera, camera::CameraModelOptions(), nullptr,
                                              &options, &error))
      << error;
  EXPECT_TRUE(camera::ValidateCameraRecording(camera, camera::CameraModel(options), &error))
      << error;

  const size_t frame_bytes = 48 * 64 * 3;
  const int64_t n = camera.NumFrames();
  // Forward in batches, then backwards one at a time (each one reopens the file): the same pixels,
  // close to the originals (Motion JPEG is lossy).
  std::vector<std::vector<uint8_t>> forward(n, std::vector<uint8_t>(frame_bytes));
  for (int64_t first = 0; first < n; first += 7) {
    std::vector<uint8_t*> batch;
    for (int64_t k = first; k < std::min<int64_t>(n, first + 7); ++k) batch.push_back(forward[k].data());
    ASSERT_TRUE(ReadFrames(camera, first, batch, &error)) << error;
  }
  std::vector<uint8_t> original(frame_bytes), again(frame_bytes);
  for (int64_t k = n - 1; k >= 0; k -= 5) {
    ASSERT_TRUE(ReadFrames(camera, k, {again.data()}, &error)) << error;
    EXPECT_EQ(again, forward[k]) << "frame " << k;
    ExtractFrames(frames_.frames, k, {original.data()}, 0, 48);
    EXPECT_LT(MeanAbsDifference(again, original), 2.0) << "frame " << k;
  }
  // Decoded into memory: the same pixels again, and a recording like any other.
  CameraRecording decoded = camera;
  ASSERT_TRUE(DecodeAllFrames(&decoded, &error)) << error;
  EXPECT_EQ(decoded.decoder, nullptr);
  ASSERT_EQ(decoded.frames.bytes.size(), frame_bytes * n);
  ExtractFrames(decoded.frames, 3, {again.data()}, 0, 48);
  EXPECT_EQ(again, forward[3]);
  // Asking beyond the end is an error, not a read past the buffer.
  EXPECT_FALSE(ReadFrames(camera, n - 1, {again.data(), original.data()}, &error));
  EXPECT_NE(error.find("clip.avi"), std::string::npos) << error;
}

TEST_F(CameraVideo, TimestampFileMustListEveryFrameInOrder) {
  const std::string video = dir_ + "/clip.avi", timestamps = dir_ + "/clip.csv";
  std::string error;
  ASSERT_TRUE(WriteCameraVideo(video, timestamps, frames_, &error)) << error;
  const int64_t n = frames_.NumFrames();
  CameraRecording camera;
  // No timestamp file at all: a video needs one.
  EXPECT_FALSE(LoadCameraFrames(video, &camera, &error));
  EXPECT_NE(error.find("--cam_timestamps"), std::string::npos) << error;
  EXPECT_FALSE(LoadCameraFrames(video, dir_ + "/missing.csv", &camera, &error));
  EXPECT_NE(error.find("missing.csv: cannot open"), std::string::npos) << error;
  // Short: fewer rows than frames.
  std::string text = "frame,t\n";
  for (int64_t k = 0; k + 1 < n; ++k) text += std::to_string(k) + "," + std::to_string(k) + "\n";
  WriteText(dir_ + "/short.csv", text);
  EXPECT_FALSE(LoadCameraFrames(video, dir_ + "/short.csv", &camera, &error));
  EXPECT_NE(error.find(std::to_string(n) + " frames but"), std::string::npos) << error;
  EXPECT_NE(error.find("lists " + std::to_string(n - 1)), std::string::npos) << error;
  // Long: more rows than frames.
  text += std::to_string(n - 1) + ",99\n" + std::to_string(n) + ",100\n";
  WriteText(dir_ + "/long.csv", text);
  EXPECT_FALSE(LoadCameraFrames(video, dir_ + "/long.csv", &camera, &error));
  EXPECT_NE(error.find("lists " + std::to_string(n + 1)), std::string::npos) << error;
  // Out of order, or a file name where a frame number belongs.
  WriteText(dir_ + "/order.csv", "frame,t\n1,0.0\n0,0.1\n");
  EXPECT_FALSE(LoadCameraFrames(video, dir_ + "/order.csv", &camera, &error));
  EXPECT_NE(error.find("order.csv: row 1: field 'frame': '1', expected 0"), std::string::npos)
      << error;
  WriteText(dir_ + "/names.csv", "frame,t\nframe_000000.png,0.0\n");
  EXPECT_FALSE(LoadCameraFrames(video, dir_ + "/names.csv", &camera, &error));
  EXPECT_NE(error.find("field 'frame'"), std::string::npos) << error;
  WriteText(dir_ + "/nan.csv", "frame,t\n0,nan\n");
  EXPECT_FALSE(LoadCameraFrames(video, dir_ + "/nan.csv", &camera, &error));
  EXPECT_NE(error.find("nan.csv: line 2"), std::string::npos) << error;
  WriteText(dir_ + "/empty.csv", "frame,t\n");
  EXPECT_FALSE(LoadCameraFrames(video, dir_ + "/empty.csv", &camera, &error));
  EXPECT_NE(error.find("empty.csv: no frames listed"), std::string::npos) << error;
}

TEST_F(CameraVideo, UnreadableVideosAreOneLineErrors) {
  std::string error;
  WriteText(dir_ + "/one.csv", "frame,t\n0,0.0\n");
  CameraRecording camera;
  // Not a video, though named like one; truncated; missing; a folder's timestamps as override.
  WriteText(dir_ + "/text.mp4", "this is not a video\n");
  EXPECT_FALSE(LoadCameraFrames(dir_ + "/text.mp4", dir_ + "/one.csv", &camera, &error));
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  EXPECT_NE(error.find("text.mp4: cannot"), std::string::npos) << error;
  ASSERT_TRUE(WriteCameraVideo(dir_ + "/clip.avi", dir_ + "/clip.csv", frames_, &error)) << error;
  std::ifstream in(dir_ + "/clip.avi", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  WriteText(dir_ + "/cut.avi", bytes.substr(0, bytes.size() / 3));
  if (LoadCameraFrames(dir_ + "/cut.avi", dir_ + "/clip.csv", &camera, &error)) {
    // The container's count survived the cut: decoding finds the end.
    std::vector<std::vector<uint8_t>> buffers(camera.NumFrames(),
                                              std::vector<uint8_t>(48 * 64 * 3));
    std::vector<uint8_t*> all;
    for (auto& buffer : buffers) all.push_back(buffer.data());
    EXPECT_FALSE(ReadFrames(camera, 0, all, &error));
  }
  EXPECT_NE(error.find("cut.avi"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  // A pickle holds its own timestamps: a timestamp file with it is refused, naming why.
  ASSERT_TRUE(WriteCameraPickle(dir_ + "/cam.p", frames_, &error)) << error;
  EXPECT_FALSE(LoadCameraFrames(dir_ + "/cam.p", dir_ + "/one.csv", &camera, &error));
  EXPECT_NE(error.find("cam.p: a camN.p pickle holds its own timestamps"), std::string::npos)
      << error;
  EXPECT_FALSE(LoadCameraFrames(dir_ + "/none.mp4", dir_ + "/one.csv", &camera, &error));
  EXPECT_NE(error.find("none.mp4: cannot open video"), std::string::npos) << error;
  // Writing: an extension without an encoder is refused before any file is made.
  EXPECT_FALSE(WriteCameraVideo(dir_ + "/clip.gif", dir_ + "/gif.csv", frames_, &error));
  EXPECT_NE(error.find("clip.gif"), std::string::npos) << error;
  EXPECT_NE(access((dir_ + "/gif.csv").c_str(), F_OK), 0);
}

TEST(VideoExtension, Recognised) {
  EXPECT_TRUE(HasVideoExtension("run/clip.MP4"));
  EXPECT_TRUE(HasVideoExtension("clip.avi"));
  EXPECT_TRUE(HasVideoExtension("a.b/clip.mkv"));
  EXPECT_FALSE(HasVideoExtension("cam1.p"));
  EXPECT_FALSE(HasVideoExtension("a.mp4/frames"));
  EXPECT_FALSE(HasVideoExtension("clip"));
}

}  // namespace
}  // namespace orientrack
