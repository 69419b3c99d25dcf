// Calibration files written by tests: a Kalibr camchain.yaml of one camera.
#ifndef ORIENTRACK_TESTS_CALIBRATION_FILES_H_
#define ORIENTRACK_TESTS_CALIBRATION_FILES_H_

#include <cstdio>
#include <string>

#include <Eigen/Core>

namespace orientrack::testing {

// cam0 with `camera` lines (camera_model, intrinsics, distortion_model, distortion_coeffs,
// resolution, each "  key: value\n"), T_cam_imu from R_cam_imu (OpenCV camera axes <- IMU; no
// translation) and timeshift_cam_imu.
inline std::string KalibrCamchain(const std::string& camera, const Eigen::Matrix3d& R_cam_imu,
                                  double timeshift_s) {
  std::string text = "cam0:\n" + camera + "  T_cam_imu:\n";
  char row[160];
  for (int i = 0; i < 3; ++i) {
    std::snprintf(row, sizeof(row), "  - [%.17g, %.17g, %.17g, 0.0]\n", R_cam_imu(i, 0),
                  R_cam_imu(i, 1), R_cam_imu(i, 2));
    text += row;
  }
  text += "  - [0.0, 0.0, 0.0, 1.0]\n";
  std::snprintf(row, sizeof(row), "  timeshift_cam_imu: %.9f\n  rostopic: /cam0/image_raw\n",
                timeshift_s);
  return text + row;
}

// EuRoC cam0's intrinsics and lens as Kalibr writes them.
inline const char kEurocKalibrCamera[] =
    "  camera_model: pinhole\n"
    "  intrinsics: [458.654, 457.296, 367.215, 248.375]\n"
    "  distortion_model: radtan\n"
    "  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]\n"
    "  resolution: [752, 480]\n";

}  // namespace orientrack::testing

#endif  // ORIENTRACK_TESTS_CALIBRATION_FILES_H_
