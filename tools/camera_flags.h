// The camera model's flags, shared by the tools that render or stitch camera frames
// (render_camera_frames, stitch_panorama): one flag per CameraModelOptions field, same name and
// default (stitch/camera_model.h). Defined once in camera_flags.cc; the image size (rows, cols)
// is not among them, since stitch_panorama takes it from the frames.
#ifndef ORIENTRACK_TOOLS_CAMERA_FLAGS_H_
#define ORIENTRACK_TOOLS_CAMERA_FLAGS_H_

#include <string>

#include <gflags/gflags.h>

#include "stitch/camera_model.h"
#include "tools/cli.h"

DECLARE_string(camera_model);
DECLARE_double(hfov_deg);
DECLARE_double(vfov_deg);
DECLARE_double(focal_length_px);

namespace orientrack {

// Fills options' projection, hfov_deg, vfov_deg and focal_length_px from the flags (rows and cols
// are left as they are). Returns 0, or kExitBadFlags after "tool: error: --camera_model=...: ..."
// on stderr. The values' ranges are CameraModelOptions::IsValid()'s to check.
[[nodiscard]] inline int CameraModelOptionsFromFlags(const char* tool,
                                                     stitch::CameraModelOptions* options) {
  if (!stitch::ParseCameraProjection(FLAGS_camera_model, &options->projection)) {
    return FailFlag(tool, "camera_model", FLAGS_camera_model, "must be equiangular or pinhole");
  }
  options->hfov_deg = FLAGS_hfov_deg;
  options->vfov_deg = FLAGS_vfov_deg;
  options->focal_length_px = FLAGS_focal_length_px;
  return 0;
}

}  // namespace orientrack

#endif  // ORIENTRACK_TOOLS_CAMERA_FLAGS_H_
