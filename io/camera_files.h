// Camera recordings in and out: the course's camN.p pickle, a folder of images with
// timestamps.csv (header `frame,t`: an image file name relative to the folder, seconds), a video
// file with such a timestamp file (frame numbers), or a
// camera folder of the ASL dataset layout (cam0/: data.csv with header `#timestamp [ns],filename`,
// the images in data/). Images of any size (all of a recording's the same), grey or colour,
// are stored RGB.
#ifndef ORIENTRACK_IO_CAMERA_FILES_H_
#define ORIENTRACK_IO_CAMERA_FILES_H_

#include <string>

#include "core/recordings.h"

namespace orientrack {

// A camN.p file (LoadCameraPickle) or, for a directory, its timestamps.csv and images (read with
// OpenCV, stored RGB). Errors name the file.
[[nodiscard]] bool LoadCameraFrames(const std::string& path, CameraRecording* camera,
                                    std::string* error);
// The same with a timestamp file: for a folder, it replaces the folder's timestamps.csv; a file
// path is then a video (io/camera_video.h) whose frames the timestamp file lists, header
// `frame,t`, frame 0, 1, ... in order, every frame once. A video without a timestamp file, or a
// .p pickle with one (it has its own), is an error that says so.
[[nodiscard]] bool LoadCameraFrames(const std::string& path, const std::string& timestamps_path,
                                    CameraRecording* camera, std::string* error);

// {'cam': uint8 (rows, cols, 3, K), 'ts': float64 (1, K)} through WritePickleProtocol4 (atomic;
// the frame bytes plus a few hundred; Python 3 loads it with pickle.load).
[[nodiscard]] bool WriteCameraPickle(const std::string& path, const CameraRecording& camera,
                                     std::string* error);
// frame_000000.png ... and timestamps.csv in `folder` (created if missing); each file atomic.
[[nodiscard]] bool WriteCameraFolder(const std::string& folder, const CameraRecording& camera,
                                     std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_IO_CAMERA_FILES_H_
