// Checks that a camera recording fits the camera model the stitcher and the vision front end use.
#ifndef ORIENTRACK_CAMERA_RECORDING_CHECKS_H_
#define ORIENTRACK_CAMERA_RECORDING_CHECKS_H_

#include <string>

#include "camera/camera_calibration.h"
#include "camera/camera_model.h"
#include "core/recordings.h"

namespace orientrack::camera {

// Frames must be uint8 (rows, cols, 3, K) with the model's rows and cols, K >= 1, and exactly K
// finite, strictly increasing timestamps. E.g. "cam3.p: key 'cam': expected frames of 240 x 320
// x 3, got shape (120, 160, 3, 10)".
[[nodiscard]] bool ValidateCameraRecording(const CameraRecording& camera, const CameraModel& model,
                                           std::string* error);

// The camera model of a recording: `calibration`'s (when not null; its resolution must be the
// frames', else "cam0: frames are 480 x 752 but sensor.yaml's resolution is 320 x 240"), or
// `options` with rows and cols taken from the frames (a recording that is not (rows, cols, 3, K)
// keeps options' size, for ValidateCameraRecording to name).
[[nodiscard]] bool CameraModelForRecording(const CameraRecording& camera,
                                           const CameraModelOptions& options,
                                           const CameraCalibration* calibration,
                                           CameraModelOptions* model, std::string* error);

}  // namespace orientrack::camera

#endif  // ORIENTRACK_CAMERA_RECORDING_CHECKS_H_
