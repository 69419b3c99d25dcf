// The camera model's flags (tools/camera_flags.h), defined once for every tool that uses them.
// Defaults are CameraModelOptions' own (a header-only struct: nothing of stitch is linked here).
#include <gflags/gflags.h>

#include "stitch/camera_model.h"

namespace {
const orientrack::stitch::CameraModelOptions kCameraDefaults;
}  // namespace

DEFINE_string(camera_model, "equiangular",
              "Camera projection: equiangular (the course's camera) or pinhole.");
DEFINE_double(hfov_deg, kCameraDefaults.hfov_deg,
              "Camera horizontal field of view [deg], in (0, 180).");
DEFINE_double(vfov_deg, kCameraDefaults.vfov_deg,
              "Camera vertical field of view [deg], in (0, 180) (equiangular).");
DEFINE_double(focal_length_px, kCameraDefaults.focal_length_px,
              "Pinhole focal length [px]; 0: from --hfov_deg.");
