// Camera recordings in and out: the course's camN.p pickle or a folder of images with
// timestamps.csv (header `frame,t`: an image file name relative to the folder, seconds), and the
// per-frame access the stitcher streams through (one small batch of frames at a time).
#ifndef ORIENTRACK_STITCH_CAMERA_FRAMES_H_
#define ORIENTRACK_STITCH_CAMERA_FRAMES_H_

#include <cstdint>
#include <string>
#include <vector>

#include "io/recordings.h"
#include "stitch/camera_model.h"

namespace orientrack::stitch {

// A camN.p file (LoadCameraPickle) or, for a directory, its timestamps.csv and images (read with
// OpenCV, stored RGB). Errors name the file.
[[nodiscard]] bool LoadCameraFrames(const std::string& path, CameraRecording* camera,
                                    std::string* error);

// {'cam': uint8 (rows, cols, 3, K), 'ts': float64 (1, K)} through WritePickleProtocol4 (atomic;
// the frame bytes plus a few hundred; Python 3 loads it with pickle.load).
[[nodiscard]] bool WriteCameraPickle(const std::string& path, const CameraRecording& camera,
                                     std::string* error);
// frame_000000.png ... and timestamps.csv in `folder` (created if missing); each file atomic.
[[nodiscard]] bool WriteCameraFolder(const std::string& folder, const CameraRecording& camera,
                                     std::string* error);

// Frames must be uint8 (rows, cols, 3, K) with the model's rows and cols, K >= 1, and exactly K
// finite timestamps. E.g. "cam3.p: key 'cam': expected frames of 240 x 320 x 3, got shape
// (120, 160, 3, 10)".
[[nodiscard]] bool ValidateCameraRecording(const CameraRecording& camera, const CameraModel& model,
                                           std::string* error);

// An empty (rows, cols, 3, K) uint8 recording in C order (numpy's default, the course's layout).
CameraRecording MakeCameraRecording(int rows, int cols, int64_t num_frames);

namespace detail {

// Copies frames [first, first + dst.size()) of a validated recording into interleaved row-major
// RGB buffers (rows * cols * 3 bytes each), only image rows [row_begin, row_end). Works for
// both memory orders; for C order (frame index fastest) it reads each cache line once per batch.
void ExtractFrames(const NdArray& frames, int64_t first, const std::vector<uint8_t*>& dst,
                   int row_begin, int row_end);

// The inverse: stores interleaved RGB buffers as frames [first, first + src.size()).
void StoreFrames(const std::vector<const uint8_t*>& src, int64_t first, int row_begin,
                 int row_end, NdArray* frames);

}  // namespace detail
}  // namespace orientrack::stitch

#endif  // ORIENTRACK_STITCH_CAMERA_FRAMES_H_
