// Frame access for CameraRecording (uint8 (rows, cols, 3, K), RGB): making an empty recording and
// copying frames in and out of interleaved RGB buffers, one small batch at a time (the stitcher,
// the simulator, the vision front end and the camera file formats stream through these).
#ifndef ORIENTRACK_CORE_CAMERA_FRAMES_H_
#define ORIENTRACK_CORE_CAMERA_FRAMES_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/recordings.h"

namespace orientrack {

// An empty (rows, cols, 3, K) uint8 recording in C order (numpy's default, the course's layout).
CameraRecording MakeCameraRecording(int rows, int cols, int64_t num_frames);

// Copies frames [first, first + dst.size()) of a validated recording into interleaved row-major
// RGB buffers (rows * cols * 3 bytes each), only image rows [row_begin, row_end). Works for
// both memory orders; for C order (frame index fastest) it reads each cache line once per batch.
void ExtractFrames(const NdArray& frames, int64_t first, const std::vector<uint8_t*>& dst,
                   int row_begin, int row_end);

// The inverse: stores interleaved RGB buffers as frames [first, first + src.size()).
void StoreFrames(const std::vector<const uint8_t*>& src, int64_t first, int row_begin,
                 int row_end, NdArray* frames);

// The pixels of a recording that stays in its file (a video), decoded on demand. Reads go
// forward; reading an earlier frame starts the file again. One reader at a time (not
// thread-safe: the callers read a batch, then work on it in parallel).
class FrameDecoder {
 public:
  virtual ~FrameDecoder() = default;
  // Frames [first, first + dst.size()) into interleaved row-major RGB buffers (rows * cols * 3
  // bytes each). False with *error naming the file and the frame.
  [[nodiscard]] virtual bool Decode(int64_t first, const std::vector<uint8_t*>& dst,
                                    std::string* error) = 0;
};

// Frames [first, first + dst.size()) of a validated recording, whole, into interleaved RGB
// buffers: copied (ExtractFrames) or decoded (camera.decoder). False with *error only when
// decoding fails.
[[nodiscard]] bool ReadFrames(const CameraRecording& camera, int64_t first,
                              const std::vector<uint8_t*>& dst, std::string* error);

// Every frame of a validated recording in order, as interleaved RGB (rows * cols * 3 bytes):
// visit(k, rgb, error), read a batch at a time (one frame at a time would read a C-order
// recording whole once per frame). Stops at the first false: visit's, or a read's (*error set).
[[nodiscard]] bool VisitFrames(
    const CameraRecording& camera,
    const std::function<bool(int64_t k, const uint8_t* rgb, std::string* error)>& visit,
    std::string* error);

// A recording whose pixels are decoded on demand, decoded into memory (for callers that need
// every frame at once, e.g. a numpy array or a camera file written out). No-op for others.
[[nodiscard]] bool DecodeAllFrames(CameraRecording* camera, std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_CORE_CAMERA_FRAMES_H_
