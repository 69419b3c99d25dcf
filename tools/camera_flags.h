// The camera model's flags, shared by the tools that render or stitch camera frames
// (render_camera_frames, stitch_panorama): one flag per CameraModelOptions field, same name and
// default (camera/camera_model.h), and --camera_calibration (a calibration YAML file). Defined
// once in camera_flags.cc; the image size (rows, cols) is not among them: it is the frames'.
#ifndef ORIENTRACK_TOOLS_CAMERA_FLAGS_H_
#define ORIENTRACK_TOOLS_CAMERA_FLAGS_H_

#include <optional>
#include <string>

#include <gflags/gflags.h>

#include "camera/camera_calibration.h"
#include "camera/camera_model.h"
#include "tools/cli.h"

DECLARE_string(camera_calibration);
DECLARE_string(camera_model);
DECLARE_double(hfov_deg);
DECLARE_double(vfov_deg);
DECLARE_double(focal_length_px);

namespace orientrack {

// Fills options' projection, hfov_deg, vfov_deg and focal_length_px from the flags (rows and cols
// are left as they are). Returns 0, or kExitBadFlags after "tool: error: --camera_model=...: ..."
// on stderr. The values' ranges are CameraModelOptions::IsValid()'s to check.
[[nodiscard]] inline int CameraModelOptionsFromFlags(const char* tool,
                                                     camera::CameraModelOptions* options) {
  if (!camera::ParseCameraProjection(FLAGS_camera_model, &options->projection)) {
    return FailFlag(tool, "camera_model", FLAGS_camera_model, "must be equiangular or pinhole");
  }
  options->hfov_deg = FLAGS_hfov_deg;
  options->vfov_deg = FLAGS_vfov_deg;
  options->focal_length_px = FLAGS_focal_length_px;
  return 0;
}

// Whether --camera_model, --hfov_deg, --vfov_deg or --focal_length_px was given: then they
// define the camera, not a calibration file's intrinsics.
inline bool CameraModelFlagsGiven() {
  for (const char* flag : {"camera_model", "hfov_deg", "vfov_deg", "focal_length_px"}) {
    if (!gflags::GetCommandLineFlagInfoOrDie(flag).is_default) return true;
  }
  return false;
}

// The calibration file --camera_calibration names: FILE, or (default "") the one beside the
// camera folder camera_path (sensor.yaml, camchain.yaml; camera::FindCameraCalibration), or
// none ("none"). *calibration is empty when there is none. Returns 0, or kExitBadInput after
// "tool: error: FILE: key ...: ..." on stderr.
[[nodiscard]] inline int CameraCalibrationFromFlags(
    const char* tool, const std::string& camera_path,
    std::optional<camera::CameraCalibration>* calibration) {
  calibration->reset();
  const std::string path = camera::CameraCalibrationPath(FLAGS_camera_calibration, camera_path);
  if (path.empty()) return 0;
  std::string error;
  camera::CameraCalibration read;
  if (!camera::ReadCameraCalibration(path, &read, &error)) return Fail(tool, error);
  *calibration = read;
  return 0;
}

}  // namespace orientrack

#endif  // ORIENTRACK_TOOLS_CAMERA_FLAGS_H_
