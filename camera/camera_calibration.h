// Camera calibration files as calibration tools write them, read with yaml-cpp:
//   - the ASL dataset layout's camera `sensor.yaml` (EuRoC, TUM-VI: `camera_model`, `intrinsics`
//     [fu, fv, cu, cv], `distortion_model`, `distortion_coefficients`, `resolution` [width,
//     height], `T_BS` {rows: 4, cols: 4, data: [16 numbers]}, camera -> body). When the folder
//     above holds imu0/sensor.yaml, its T_BS (IMU -> body) is composed in, so that the rig is
//     IMU <- camera (our body frame is the IMU's);
//   - Kalibr's `camchain.yaml` (`cam0:` with `camera_model`, `intrinsics`, `distortion_model`,
//     `distortion_coeffs`, `resolution`, `T_cam_imu` (4 x 4, IMU -> camera), `timeshift_cam_imu`
//     (t_imu = t_cam + shift)); the first camera, cam0, is read.
// Camera models: pinhole; distortion models: none, radtan / radial-tangential, equidistant (see
// camera/camera_model.h). The extrinsics are in OpenCV's camera axes (x right, y down, z
// forward); CameraCalibration holds ours (converted with camera_model.h's OpenCvFromOurAxes).
#ifndef ORIENTRACK_CAMERA_CAMERA_CALIBRATION_H_
#define ORIENTRACK_CAMERA_CAMERA_CALIBRATION_H_

#include <optional>
#include <string>

#include <Eigen/Core>

#include "camera/camera_model.h"

namespace orientrack::camera {

struct CameraCalibration {
  std::string file;    // the file read
  std::string format;  // "asl" or "kalibr"
  // Pinhole, rows and cols from `resolution`, intrinsics and distortion from the file.
  CameraModelOptions model;
  // R_body_camera (our camera axes), when the file has the extrinsic.
  std::optional<Eigen::Matrix3d> R_body_camera;
  // Camera timestamp minus the capture instant on the IMU clock [s] (orientrack's
  // camera_time_offset_s; Kalibr's -timeshift_cam_imu), when the file has it.
  std::optional<double> time_offset_s;
};

// False with one line naming the file and the key, e.g.
//   "cam0/sensor.yaml: key 'intrinsics': expected 4 numbers, got 3"
//   "camchain.yaml: key 'cam0.distortion_model': unknown model 'fov' (none, radtan, equidistant)"
//   "sensor.yaml:3:5: not YAML: ..." (the parser's line and column).
[[nodiscard]] bool ReadCameraCalibration(const std::string& path, CameraCalibration* calibration,
                                         std::string* error);

// The calibration file that sits beside camera frames: for a folder, its sensor.yaml (ASL) or
// camchain.yaml; "" when there is none.
std::string FindCameraCalibration(const std::string& camera_path);

// The calibration file a user's choice names (the tools' --camera_calibration, Python's
// camera_calibration=): `requested` itself, or for "" the one beside the frames at camera_path,
// or for "none" no file (""), which is also the answer when none lies beside them.
std::string CameraCalibrationPath(const std::string& requested, const std::string& camera_path);

}  // namespace orientrack::camera

#endif  // ORIENTRACK_CAMERA_CAMERA_CALIBRATION_H_
