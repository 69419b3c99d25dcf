// camera::RenderCameraFrames: the camera simulator. Renders what the camera sees along an
// orientation trajectory from an equirectangular world image (the panorama convention of
// panorama_geometry.h), at the capture instants t_k = t0 + k / rate_hz whose whole exposure
// [t_k - exposure_s / 2, t_k + exposure_s / 2] lies within the trajectory's span [t0, t1].
//
// Camera orientation: R_world_camera(t) = R_world_body(t) * R_body_camera (the rig rotation).
// Timestamps: frame k is stamped t_k + time_offset_s (the camera's clock), rendered at t_k.
// Motion blur: with exposure_s > 0 a frame is the mean of n sub-views rendered at
//   t_k + exposure_s * ((i + 0.5) / n - 0.5),  i = 0 .. n-1,
// i.e. the image integrated over the exposure (midpoint rule). Automatic n: the camera's path
// angle over the exposure (a geodesic between trajectory samples) times the largest pixel
// density of the camera, over 0.5 px, rounded up, capped at kMaxAutoExposureSubviews.
//
// Anti-aliasing: each camera pixel is the mean of s x s bilinear samples spread over the pixel
// (a box filter, like the reference photograph's area resampling); a world image more than twice
// finer than the camera is first area-reduced to twice the camera's resolution.
#ifndef ORIENTRACK_CAMERA_SIMULATOR_H_
#define ORIENTRACK_CAMERA_SIMULATOR_H_

#include <cstdint>
#include <functional>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "camera/camera_model.h"
#include "core/cancellation.h"
#include "core/recordings.h"

namespace orientrack::camera {

// Cap of the automatic sub-view count per frame (RenderOptions::exposure_subviews = 0): the
// render time grows with it. A camera turning faster than 32 px per exposure gets sub-views
// more than 0.5 px apart (RenderReport::frames_at_subview_cap counts those frames).
inline constexpr int kMaxAutoExposureSubviews = 64;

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
  // R_body_camera as a rotation vector [deg] (axis times angle, in the body frame): how the
  // camera is turned against the body. Finite, angle < 180 deg. Default 0, 0, 0 (camera = body).
  Eigen::Vector3d camera_rotation_deg = Eigen::Vector3d::Zero();
  // Camera clock minus trajectory (IMU) clock [s], |offset| <= 10: the frame captured at
  // trajectory time t is stamped t + time_offset_s. Default 0.
  double time_offset_s = 0.0;
  // Exposure time [s], in [0, 1) and below the frame period 1 / rate_hz; 0 = no motion blur.
  // Default 0.
  double exposure_s = 0.0;
  // Sub-views per exposed frame, in [0, 1024]; 0 = automatic (sub-views at most 0.5 px apart,
  // at most kMaxAutoExposureSubviews). Ignored when exposure_s = 0. Default 0.
  int exposure_subviews = 0;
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
  int max_subviews = 0;               // most sub-views of one frame (1 without blur)
  double mean_subviews = 0.0;         // over the frames
  int64_t frames_at_subview_cap = 0;  // automatic count capped: sub-views over 0.5 px apart
};

// An equirectangular world photograph as RGB CV_8UC3 (cv::imread, converted from BGR). Errors
// name the file: unreadable, empty, or not roughly 2:1.
[[nodiscard]] bool LoadWorldImage(const std::string& path, cv::Mat* world_rgb,
                                  std::string* error);
// The same checks for an image already in memory (the Python package's arrays): CV_8UC3, at
// least 2 rows, width / height in [1.9, 2.1]. `name` starts the message, e.g.
// "world.jpg: 4 x 4 is not an equirectangular (2:1) world image".
[[nodiscard]] bool CheckWorldImage(const cv::Mat& world_rgb, const std::string& name,
                                   std::string* error);

// world_rgb: CV_8UC3 RGB, 2:1 equirectangular. The output holds uint8 (rows, cols, 3, K) RGB
// frames in C order (the course's layout) and their timestamps. Fails (with *error) on invalid
// options, an empty/one-sample trajectory, options.cancelled ("interrupted") and OpenCV errors.
[[nodiscard]] bool RenderCameraFrames(const cv::Mat& world_rgb, const Trajectory& trajectory,
                                      const RenderOptions& options, CameraRecording* camera,
                                      RenderReport* report, std::string* error);

}  // namespace orientrack::camera

#endif  // ORIENTRACK_CAMERA_SIMULATOR_H_
