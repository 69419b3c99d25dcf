// stitch::RenderCameraFrames: the camera simulator. Renders what the camera sees along an
// orientation trajectory from an equirectangular world image (the panorama convention of
// panorama_geometry.h), at t0 + k / rate_hz within the trajectory's span.
//
// Anti-aliasing: each camera pixel is the mean of s x s bilinear samples spread over the pixel
// (a box filter, like the reference photograph's area resampling); a world image more than twice
// finer than the camera is first area-reduced to twice the camera's resolution.
#ifndef ORIENTRACK_STITCH_SIMULATOR_H_
#define ORIENTRACK_STITCH_SIMULATOR_H_

#include <cstdint>
#include <functional>
#include <string>

#include <opencv2/core.hpp>

#include "core/cancellation.h"
#include "core/recordings.h"
#include "stitch/camera_model.h"

namespace orientrack::stitch {

struct RenderOptions {
  CameraModelOptions camera;  // the simulated camera. Default: the course's 240 x 320, 60 x 45 deg.
  double rate_hz = 10.0;      // frame rate [Hz], in (0, 10000]. Default 10.
  // Gaussian pixel noise, standard deviation in 8-bit levels, in [0, 100]. Default 0.
  double noise_std = 0.0;
  uint64_t seed = 1;          // noise seed; same seed, same frames. Default 1.
  // Samples per pixel along each axis, in [0, 16]; 0 = automatic (2 to 4 by the ratio of
  // camera to world pixel size). Default 0.
  int supersampling = 0;
  int num_threads = 0;        // 0 = all hardware threads. Default 0.
  // Called after each frame with (frames done, total frames); may be empty.
  std::function<void(int64_t, int64_t)> progress;
  // Polled before each frame; when it returns true rendering stops with "interrupted". May be empty.
  CancelledCallback cancelled;
  [[nodiscard]] bool IsValid(std::string* error) const;
};

struct RenderReport {
  int64_t frames = 0;
  int supersampling = 0;    // the factor used
  int world_width_px = 0;   // after any area reduction
  double render_time_s = 0.0;
};

// An equirectangular world photograph as RGB CV_8UC3 (cv::imread, converted from BGR). Errors
// name the file: unreadable, empty, or not roughly 2:1.
[[nodiscard]] bool LoadWorldImage(const std::string& path, cv::Mat* world_rgb,
                                  std::string* error);

// world_rgb: CV_8UC3 RGB, 2:1 equirectangular. The output holds uint8 (rows, cols, 3, K) RGB
// frames in C order (the course's layout) and their timestamps. Fails (with *error) on invalid
// options, an empty/one-sample trajectory, options.cancelled ("interrupted") and OpenCV errors.
[[nodiscard]] bool RenderCameraFrames(const cv::Mat& world_rgb, const Trajectory& trajectory,
                                      const RenderOptions& options, CameraRecording* camera,
                                      RenderReport* report, std::string* error);

}  // namespace orientrack::stitch

#endif  // ORIENTRACK_STITCH_SIMULATOR_H_
