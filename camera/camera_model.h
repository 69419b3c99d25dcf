// The camera that looks at the world: pixel <-> ray in the camera frame.
//
// Camera frame (ours, used everywhere in orientrack): x optical axis, y left, z up, like the body
// frame; world ray = R(q_world_camera) * ray. Calibration tools (OpenCV, Kalibr, the ASL
// datasets) use x right, y down, z forward: OpenCvFromOurAxes below is the one conversion.
// Pixel coordinates are continuous (row, col) with pixel centres at integers: pixel (r, c) spans
// rows [r - 0.5, r + 0.5) and columns [c - 0.5, c + 0.5) (OpenCV's convention, row = v, col = u).
//
// Equiangular (the course's camera): pixels evenly spaced in azimuth and elevation,
//   azimuth   = (cols / 2 - (c + 0.5)) * hfov / cols
//   elevation = (rows / 2 - (r + 0.5)) * vfov / rows
//   ray       = (cos el cos az, cos el sin az, sin el)
// Pinhole, as calibration tools write it: with the ray in OpenCV's axes (a, b, 1) (a = -y / x,
// b = -z / x in ours), lens distortion moves (a, b) to (a_d, b_d) and
//   col = fx a_d + cx,  row = fy b_d + cy.
// Distortion models (OpenCV's and Kalibr's definitions, r^2 = a^2 + b^2):
//   none
//   radial-tangential (OpenCV's default model, Kalibr's `radtan`): coefficients k1, k2, p1, p2, k3
//     a_d = a (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 a b + p2 (r^2 + 2 a^2)
//     b_d = b (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 b^2) + 2 p2 a b
//   equidistant (OpenCV's cv::fisheye, Kalibr's `equidistant`): coefficients k1, k2, k3, k4
//     theta = angle of the ray from the optical axis (up to 180 deg),
//     theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8),
//     (a_d, b_d) = theta_d (a, b) / r
// Unprojection inverts the distortion exactly (Newton's method to 1e-12 px), not with a remap.
// Distortion polynomials fold back beyond the lens's field of view: rays further from the axis
// than the image's corners (plus 5 %) are outside the image.
#ifndef ORIENTRACK_CAMERA_CAMERA_MODEL_H_
#define ORIENTRACK_CAMERA_CAMERA_MODEL_H_

#include <array>
#include <string>

#include <Eigen/Core>

namespace orientrack::camera {

// Image sizes a camera may have, rows and cols each [px].
inline constexpr int kMinImageSize = 16;
inline constexpr int kMaxImageSize = 100000;
// The longest focal length taken [px]: across the widest image a field of view under 0.01 deg.
inline constexpr double kMaxFocalLengthPx = 1e9;

// A vector in our camera axes (x forward, y left, z up) in OpenCV's (x right, y down, z
// forward), and back; as a rotation, R_opencv_ours (v_opencv = R * v_ours).
inline Eigen::Vector3d OpenCvFromOurAxes(const Eigen::Vector3d& v) {
  return Eigen::Vector3d(-v.y(), -v.z(), v.x());
}
inline Eigen::Vector3d OurFromOpenCvAxes(const Eigen::Vector3d& v) {
  return Eigen::Vector3d(v.z(), -v.x(), -v.y());
}
Eigen::Matrix3d OpenCvFromOurCameraAxes();

enum class CameraProjection { kEquiangular, kPinhole };
const char* CameraProjectionName(CameraProjection projection);
// "equiangular" or "pinhole"; false for anything else.
[[nodiscard]] bool ParseCameraProjection(const std::string& name, CameraProjection* projection);

enum class LensDistortion { kNone, kRadialTangential, kEquidistant };
// "none", "radial-tangential", "equidistant".
const char* LensDistortionName(LensDistortion distortion);
// Also accepts the names calibration files use: "radtan", "plumb_bob" (radial-tangential),
// "fisheye", "equi" (equidistant). False for anything else.
[[nodiscard]] bool ParseLensDistortion(const std::string& name, LensDistortion* distortion);
// Coefficients the model takes: 0, 4 or 5 (k3 optional: 4 means k3 = 0), 4.
int MinDistortionCoefficients(LensDistortion distortion);
int MaxDistortionCoefficients(LensDistortion distortion);

struct CameraModelOptions {
  CameraProjection projection = CameraProjection::kEquiangular;
  int rows = 240;  // image height [px], in [kMinImageSize, kMaxImageSize]. Default 240.
  int cols = 320;  // image width [px], in [kMinImageSize, kMaxImageSize]. Default 320.
  // Horizontal field of view (equiangular) [deg], in (0, 180). Default 60.
  double hfov_deg = 60.0;
  // Vertical field of view (equiangular) [deg], in (0, 180). Default 45.
  double vfov_deg = 45.0;
  // Pinhole focal length [px], > 0. Default 0: the focal length that gives hfov_deg horizontally,
  // cols / 2 / tan(hfov / 2). Ignored when fx_px is given.
  double focal_length_px = 0.0;
  // Calibrated pinhole intrinsics [px], OpenCV's fx, fy, cx, cy. fx_px = 0 (default): none, the
  // centred camera of focal_length_px (cx = cols / 2 - 0.5, cy = rows / 2 - 0.5). Given: fx, fy
  // > 0 and (cx, cy) inside the image.
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  // Lens distortion (pinhole only). Default none.
  LensDistortion distortion = LensDistortion::kNone;
  // Its coefficients in the order above (radial-tangential k1, k2, p1, p2, k3; equidistant
  // k1..k4), the rest 0. Finite; the distortion must keep the image's border one-to-one.
  std::array<double, 5> distortion_coefficients{};
  // On failure sets *error, e.g. "CameraModelOptions::hfov_deg = 200: must be in (0, 180)".
  [[nodiscard]] bool IsValid(std::string* error) const;
};

class CameraModel {
 public:
  // options must be valid (IsValid); CHECKed as a programmer error.
  explicit CameraModel(const CameraModelOptions& options);

  const CameraModelOptions& options() const { return options_; }
  CameraProjection projection() const { return options_.projection; }
  LensDistortion distortion() const { return options_.distortion; }
  int rows() const { return options_.rows; }
  int cols() const { return options_.cols; }
  // Angles between the rays through the middles of the left and right (top and bottom) image
  // borders [rad].
  double hfov_rad() const { return hfov_rad_; }
  double vfov_rad() const { return vfov_rad_; }
  // Pinhole: the mean of fx and fy [px].
  double focal_length_px() const { return 0.5 * (fx_ + fy_); }
  double fx_px() const { return fx_; }
  double fy_px() const { return fy_; }
  double cx_px() const { return cx_; }
  double cy_px() const { return cy_; }
  // The equiangular model, or a pinhole without distortion whose principal point is the image
  // centre and whose pixels are square: the stitcher's and simulator's separable fast paths.
  bool IsCentredUndistorted() const { return centred_undistorted_; }
  // Angle subtended by one pixel at the image centre, horizontally [rad].
  double PixelAngleRad() const;
  // Largest angle between the optical axis and a ray that lands in the image (its corners), and
  // the largest one RayToPixel maps (5 % beyond, where the distortion is still one-to-one) [rad].
  double MaxImageAngleRad() const { return max_image_angle_rad_; }
  double MaxRayAngleRad() const { return max_ray_angle_rad_; }

  // Unit ray in the camera frame through continuous pixel coordinates (row, col).
  Eigen::Vector3d PixelToRay(double row, double col) const;
  // Pixel coordinates of a camera-frame ray (any length > 0). False when the ray does not
  // hit the image, i.e. lands outside [-0.5, rows - 0.5] x [-0.5, cols - 0.5], points backwards
  // or lies beyond MaxRayAngleRad; the coordinates are ProjectRay's.
  bool RayToPixel(const Eigen::Vector3d& ray_camera, double* row, double* col) const;
  // The same coordinates, true wherever they are meaningful (the ray is not zero, and within
  // MaxRayAngleRad; pinhole without distortion: in front), also outside the image.
  bool ProjectRay(const Eigen::Vector3d& ray_camera, double* row, double* col) const;
  // ProjectRay with the Jacobian of (row, col) with respect to the ray [px per unit of ray]:
  // analytic for the equiangular model (false also on its poles, where the azimuth has none),
  // forward differences (step 1e-6) for the pinhole models.
  bool ProjectRayWithJacobian(const Eigen::Vector3d& ray_camera, double* row, double* col,
                              Eigen::Matrix<double, 2, 3>* d_pixel_d_ray) const;

  // Pinhole: OpenCV's normalised coordinates (a, b) of a ray distorted, and undistorted again
  // (exact inverse within the valid field). Exposed for the tests against OpenCV.
  Eigen::Vector2d Distort(const Eigen::Vector2d& ab) const;
  Eigen::Vector2d Undistort(const Eigen::Vector2d& ab_distorted) const;

 private:
  // Distortion of the radius (radial-tangential: of r, along a ray with p1 = p2 = 0;
  // equidistant: theta_d of theta).
  double DistortRadius(double radius) const;

  CameraModelOptions options_;
  double hfov_rad_ = 0.0;
  double vfov_rad_ = 0.0;
  double fx_ = 0.0, fy_ = 0.0, cx_ = 0.0, cy_ = 0.0;
  bool centred_undistorted_ = true;
  double max_image_angle_rad_ = 0.0;
  double max_ray_angle_rad_ = 0.0;
};

}  // namespace orientrack::camera

#endif  // ORIENTRACK_CAMERA_CAMERA_MODEL_H_
