// stitch::StitchPanorama: camera frames + an orientation trajectory -> an RGBA panorama.
//
// Each frame's orientation is the trajectory slerped at the frame's timestamp
// (Trajectory::Interpolate); frames outside the trajectory are skipped and counted. The world ray
// of every panorama pixel in a frame's footprint is rotated into the camera and the frame sampled
// bilinearly (inverse mapping: no holes, no seam at +-180 deg); the mapping is exact every 8
// panorama columns and interpolated in between (within 0.05 px, detail::MapRowSegmentFast).
// Frames are streamed from the uint8 recording a small batch at a time: memory is the panorama
// plus a few frames.
#ifndef ORIENTRACK_STITCH_STITCHER_H_
#define ORIENTRACK_STITCH_STITCHER_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "camera/camera_model.h"
#include "core/cancellation.h"
#include "core/recordings.h"
#include "stitch/panorama_geometry.h"

namespace orientrack::stitch {

enum class BlendMode {
  kAverage,    // plain mean of the frames covering a pixel
  kFeather,    // weighted mean, weights falling off towards each frame's border
  kMultiband,  // Laplacian-pyramid blending in float, cyclic in azimuth (detail/multiband.h)
};
const char* BlendModeName(BlendMode mode);
[[nodiscard]] bool ParseBlendMode(const std::string& name, BlendMode* mode);

struct StitchOptions {
  camera::CameraModelOptions camera;  // the camera that took the frames. Default: the course's.
  PanoramaProjection projection = PanoramaProjection::kEquirectangular;
  int width_px = 1920;  // panorama width [px], even, in [8, 65536]. Default 1920.
  // Vertical extent of the cylindrical panorama, +-this elevation [deg], in (0, 89].
  // Default 60. Ignored for equirectangular (always +-90).
  double cylindrical_max_elevation_deg = 60.0;
  BlendMode blend = BlendMode::kFeather;
  // Pyramid levels for kMultiband, in [1, 10]; fewer when 2^(levels-1) does not divide the
  // panorama's width and height. Default 5.
  int multiband_num_bands = 5;
  int num_threads = 0;          // worker threads, 0 = all hardware threads. Default 0.
  int frames_per_batch = 16;    // frames unpacked at a time, in [1, 256]. Default 16.
  // Frames not to stitch (indices into the recording, each in [0, frames)), e.g. those a vision
  // solve could not verify (its summary's frames_dropped). Default none.
  std::vector<int64_t> excluded_frames;
  // Called after each batch with (frames done, total frames); may be empty.
  std::function<void(int64_t, int64_t)> progress;
  // Polled between batches of frames; when it returns true the stitch stops with "interrupted".
  // May be empty.
  CancelledCallback cancelled;
  // On failure sets *error, e.g. "StitchOptions::width_px = 1001: must be even and in [8, 65536]".
  [[nodiscard]] bool IsValid(std::string* error) const;
};

struct StitchReport {
  int64_t frames = 0;          // frames in the recording
  int64_t frames_used = 0;     // frames stitched
  int64_t frames_skipped = 0;  // frames whose timestamp is outside the trajectory
  std::vector<int64_t> skipped_frames;  // their indices (the first 1000)
  int64_t frames_excluded = 0;  // frames left out by StitchOptions::excluded_frames
  double megapixels = 0.0;     // camera pixels stitched [Mpx]
  double stitch_time_s = 0.0;  // wall time of the stitching itself
  double covered_fraction = 0.0;  // panorama pixels with alpha 255
  int width_px = 0, height_px = 0;
};

// panorama_rgba: CV_8UC4 in R, G, B, A order; alpha 255 where any frame contributed, else 0
// (colour 0 there). The camera must be valid for options.camera (camera::ValidateCameraRecording).
// Fails on invalid options, bad frames, when no frame lies within the trajectory, on
// options.cancelled ("interrupted") and on OpenCV errors (in words, nothing thrown).
[[nodiscard]] bool StitchPanorama(const CameraRecording& camera, const Trajectory& trajectory,
                                  const StitchOptions& options, cv::Mat* panorama_rgba,
                                  StitchReport* report, std::string* error);

// PNG bytes of an RGBA panorama, and the atomic write of them (temporary file + rename).
[[nodiscard]] bool EncodePanoramaPng(const cv::Mat& panorama_rgba, std::string* png,
                                     std::string* error);
[[nodiscard]] bool WritePanoramaPng(const std::string& path, const cv::Mat& panorama_rgba,
                                    std::string* error);

}  // namespace orientrack::stitch

#endif  // ORIENTRACK_STITCH_STITCHER_H_
