// The camera model's flags (tools/camera_flags.h), defined once for every tool that uses them.
// Defaults are CameraModelOptions' own (a header-only struct: nothing of stitch is linked here).
#include <gflags/gflags.h>

#include "camera/camera_model.h"

namespace {
const orientrack::camera::CameraModelOptions kCameraDefaults;
}  // namespace

DEFINE_string(camera_calibration, "",
              "Camera calibration YAML: an ASL sensor.yaml or a Kalibr camchain.yaml (pinhole; "
              "distortion none, radtan or equidistant). Its intrinsics define the camera unless "
              "--camera_model, --hfov_deg, --vfov_deg or --focal_length_px is given; its "
              "extrinsic and time shift are the priors of R_body_camera and the time offset "
              "unless --camera_rotation_deg / --time_offset_s is given. Default: sensor.yaml or "
              "camchain.yaml in the camera folder if there is one; none: no file.");
DEFINE_string(camera_model, "equiangular",
              "Camera projection: equiangular (the course's camera) or pinhole.");
DEFINE_double(hfov_deg, kCameraDefaults.hfov_deg,
              "Camera horizontal field of view [deg], in (0, 180).");
DEFINE_double(vfov_deg, kCameraDefaults.vfov_deg,
              "Camera vertical field of view [deg], in (0, 180) (equiangular).");
DEFINE_double(focal_length_px, kCameraDefaults.focal_length_px,
              "Pinhole focal length [px]; 0: from --hfov_deg.");
