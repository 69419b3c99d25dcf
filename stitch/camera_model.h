// The camera that looks at the world: pixel <-> ray in the camera/body frame.
//
// Camera frame = body frame: x optical axis, y left, z up. World ray = R(q_world_body) * ray.
// Pixel coordinates are continuous (row, col) with pixel centres at integers: pixel (r, c) spans
// rows [r - 0.5, r + 0.5) and columns [c - 0.5, c + 0.5).
//
// Equiangular (the course's camera): pixels evenly spaced in azimuth and elevation,
//   azimuth   = (cols / 2 - (c + 0.5)) * hfov / cols
//   elevation = (rows / 2 - (r + 0.5)) * vfov / rows
//   ray       = (cos el cos az, cos el sin az, sin el)
// Pinhole: ray ~ (f, cols / 2 - (c + 0.5), rows / 2 - (r + 0.5)) with f the focal length in pixels.
#ifndef ORIENTRACK_STITCH_CAMERA_MODEL_H_
#define ORIENTRACK_STITCH_CAMERA_MODEL_H_

#include <string>

#include <Eigen/Core>

namespace orientrack::stitch {

enum class CameraProjection { kEquiangular, kPinhole };
const char* CameraProjectionName(CameraProjection projection);
// "equiangular" or "pinhole"; false for anything else.
[[nodiscard]] bool ParseCameraProjection(const std::string& name, CameraProjection* projection);

struct CameraModelOptions {
  CameraProjection projection = CameraProjection::kEquiangular;
  int rows = 240;  // image height [px]. Default 240.
  int cols = 320;  // image width [px]. Default 320.
  // Horizontal field of view (equiangular) [deg], in (0, 180). Default 60.
  double hfov_deg = 60.0;
  // Vertical field of view (equiangular) [deg], in (0, 180). Default 45.
  double vfov_deg = 45.0;
  // Pinhole focal length [px], > 0. Default 0: the focal length that gives hfov_deg horizontally,
  // cols / 2 / tan(hfov / 2).
  double focal_length_px = 0.0;
  // On failure sets *error, e.g. "CameraModelOptions::hfov_deg = 200: must be in (0, 180)".
  [[nodiscard]] bool IsValid(std::string* error) const;
};

class CameraModel {
 public:
  // options must be valid (IsValid); CHECKed as a programmer error.
  explicit CameraModel(const CameraModelOptions& options);

  const CameraModelOptions& options() const { return options_; }
  CameraProjection projection() const { return options_.projection; }
  int rows() const { return options_.rows; }
  int cols() const { return options_.cols; }
  double hfov_rad() const { return hfov_rad_; }
  double vfov_rad() const { return vfov_rad_; }
  double focal_length_px() const { return focal_length_px_; }
  // Angle subtended by one pixel at the image centre, horizontally [rad].
  double PixelAngleRad() const;

  // Unit ray in the camera frame through continuous pixel coordinates (row, col).
  Eigen::Vector3d PixelToRay(double row, double col) const;
  // Pixel coordinates of a camera-frame ray (any length > 0). False when the ray does not
  // hit the image, i.e. lands outside [-0.5, rows - 0.5] x [-0.5, cols - 0.5] or points backwards.
  bool RayToPixel(const Eigen::Vector3d& ray_camera, double* row, double* col) const;

 private:
  CameraModelOptions options_;
  double hfov_rad_ = 0.0;
  double vfov_rad_ = 0.0;
  double focal_length_px_ = 0.0;
};

}  // namespace orientrack::stitch

#endif  // ORIENTRACK_STITCH_CAMERA_MODEL_H_
