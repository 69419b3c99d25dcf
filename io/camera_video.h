// Camera frames from a video file (anything OpenCV's video I/O reads: MP4 / H.264, AVI / MJPEG,
// MKV, ...) with its timestamps. The recording keeps the video's shape only; its pixels are
// decoded from the file a batch at a time when read (core/camera_frames.h ReadFrames), so a long
// video is never in memory at once.
#ifndef ORIENTRACK_IO_CAMERA_VIDEO_H_
#define ORIENTRACK_IO_CAMERA_VIDEO_H_

#include <string>
#include <vector>

#include "core/recordings.h"

namespace orientrack {

// The file name's extension with its dot, in lower case ("clip.MP4" -> ".mp4"); "" for none.
std::string FileExtension(const std::string& path);

// Where a written video's timestamps go: the video's name with .csv ("run/clip.avi" ->
// "run/clip.csv").
std::string VideoTimestampsPath(const std::string& video_path);

// True for a file name ending in a video container's extension (.mp4, .avi, .mkv, .mov, ...,
// any case): the name LoadCameraFrames asks a timestamp file for.
bool HasVideoExtension(const std::string& path);

// Opens `video_path` (decoding its first frame for the size) with timestamp_s[k] the capture
// time of its frame k [s], one per frame: a video with more or fewer frames than timestamps is
// an error ("clip.mp4: 120 frames but timestamps.csv lists 100"), checked against the
// container's frame count when opened and again while decoding. `timestamps_source` names the
// timestamp file in messages. Errors name the file.
[[nodiscard]] bool OpenCameraVideo(const std::string& video_path,
                                   const std::vector<double>& timestamp_s,
                                   const std::string& timestamps_source, CameraRecording* camera,
                                   std::string* error);

// Writes a recording as a video (`path`'s extension picks the container: .avi is Motion JPEG,
// .mp4 / .mov / .m4v MPEG-4 part 2, .mkv either; quality as the back end gives it: lossy) at the
// frame rate of its mean frame interval, and its timestamps as `timestamps_path` (frame,t).
// Each file written under a temporary name, then renamed.
[[nodiscard]] bool WriteCameraVideo(const std::string& path, const std::string& timestamps_path,
                                    const CameraRecording& camera, std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_IO_CAMERA_VIDEO_H_
