#include "camera/camera_model.h"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>
#include <glog/logging.h>

#include "core/option_error.h"
#include "core/units.h"

namespace orientrack::camera {
namespace {

bool Fail(const std::string& field, double value, const std::string& rule, std::string* error) {
  return FailOption("CameraModelOptions", field, value, rule, error);
}

// Samples per image border when the field of view is measured.
constexpr int kBorderSamples = 64;
// Rays up to this factor times the corners' angle from the axis are mapped (then the distortion
// polynomial is checked to stay one-to-one that far).
constexpr double kRayAngleMargin = 1.05;

// Radial distortion factor 1 + k1 r^2 + k2 r^4 + k3 r^6 and its derivative in r^2.
void RadialFactor(const std::array<double, 5>& k, double r2, double* factor, double* d_factor) {
  *factor = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
  *d_factor = k[0] + r2 * (2.0 * k[1] + 3.0 * r2 * k[4]);
}

// theta_d(theta) of the equidistant model and its derivative.
void EquidistantRadius(const std::array<double, 5>& k, double theta, double* theta_d,
                       double* d_theta_d) {
  const double t2 = theta * theta;
  *theta_d = theta * (1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
  *d_theta_d = 1.0 + t2 * (3.0 * k[0] + t2 * (5.0 * k[1] + t2 * (7.0 * k[2] + t2 * 9.0 * k[3])));
}

// theta with theta_d(theta) = theta_d (Newton from theta_d; the model is valid only where
// theta_d is increasing, which IsValid checks over the image).
double InverseEquidistant(const std::array<double, 5>& k, double theta_d) {
  double theta = theta_d;
  for (int i = 0; i < 50; ++i) {
    double value = 0.0, slope = 0.0;
    EquidistantRadius(k, theta, &value, &slope);
    if (!(slope > 1e-12)) break;
    const double step = (value - theta_d) / slope;
    theta = std::clamp(theta - step, 0.0, kPi);
    if (std::fabs(step) < 1e-15) break;
  }
  return theta;
}

// Whether the radius mapping (radial-tangential: r -> r (1 + k1 r^2 + ...) along a ray;
// equidistant: theta -> theta_d) increases from 0 until it passes `distorted_radius`, and where
// it stops increasing (*fold, the largest undistorted radius up to which it is one-to-one; kPi
// or 1e6 when it never folds within the search).
bool MonotoneUpTo(LensDistortion distortion, const std::array<double, 5>& k,
                  double distorted_radius, double* fold) {
  const bool equidistant = distortion == LensDistortion::kEquidistant;
  const double max_radius = equidistant ? kPi : 1e3;
  const int steps = 20000;
  bool reached = false;
  double previous = 0.0;
  *fold = max_radius;
  for (int i = 1; i <= steps; ++i) {
    // Finer steps near the axis: radius = max_radius * (i / steps)^2.
    const double f = static_cast<double>(i) / steps;
    const double radius = max_radius * f * f;
    double value = 0.0;
    if (equidistant) {
      double slope = 0.0;
      EquidistantRadius(k, radius, &value, &slope);
    } else {
      double factor = 0.0, d_factor = 0.0;
      RadialFactor(k, radius * radius, &factor, &d_factor);
      value = radius * factor;
    }
    if (!(value > previous)) {
      *fold = max_radius * std::pow(static_cast<double>(i - 1) / steps, 2);
      return reached;
    }
    if (value >= distorted_radius) reached = true;
    previous = value;
  }
  return reached;
}

}  // namespace

Eigen::Matrix3d OpenCvFromOurCameraAxes() {
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; ++i) R.col(i) = OpenCvFromOurAxes(Eigen::Vector3d::Unit(i));
  return R;
}

const char* CameraProjectionName(CameraProjection projection) {
  switch (projection) {
    case CameraProjection::kEquiangular: return "equiangular";
    case CameraProjection::kPinhole: return "pinhole";
  }
  return "unknown";
}

bool ParseCameraProjection(const std::string& name, CameraProjection* projection) {
  if (name == "equiangular") {
    *projection = CameraProjection::kEquiangular;
  } else if (name == "pinhole") {
    *projection = CameraProjection::kPinhole;
  } else {
    return false;
  }
  return true;
}

const char* LensDistortionName(LensDistortion distortion) {
  switch (distortion) {
    case LensDistortion::kNone: return "none";
    case LensDistortion::kRadialTangential: return "radial-tangential";
    case LensDistortion::kEquidistant: return "equidistant";
  }
  return "unknown";
}

bool ParseLensDistortion(const std::string& name, LensDistortion* distortion) {
  if (name == "none") {
    *distortion = LensDistortion::kNone;
  } else if (name == "radial-tangential" || name == "radtan" || name == "plumb_bob") {
    *distortion = LensDistortion::kRadialTangential;
  } else if (name == "equidistant" || name == "fisheye" || name == "equi") {
    *distortion = LensDistortion::kEquidistant;
  } else {
    return false;
  }
  return true;
}

int MinDistortionCoefficients(LensDistortion distortion) {
  return distortion == LensDistortion::kNone ? 0 : 4;
}

int MaxDistortionCoefficients(LensDistortion distortion) {
  switch (distortion) {
    case LensDistortion::kNone: return 0;
    case LensDistortion::kRadialTangential: return 5;
    case LensDistortion::kEquidistant: return 4;
  }
  return 0;
}

bool CameraModelOptions::IsValid(std::string* error) const {
  if (rows < kMinImageSize || rows > kMaxImageSize) {
    return Fail("rows", rows, "must be in [16, 100000]", error);
  }
  if (cols < kMinImageSize || cols > kMaxImageSize) {
    return Fail("cols", cols, "must be in [16, 100000]", error);
  }
  if (!(hfov_deg > 0.0 && hfov_deg < 180.0)) {
    return Fail("hfov_deg", hfov_deg, "must be in (0, 180)", error);
  }
  if (!(vfov_deg > 0.0 && vfov_deg < 180.0)) {
    return Fail("vfov_deg", vfov_deg, "must be in (0, 180)", error);
  }
  // Focal lengths: at most kMaxFocalLengthPx (a field of view of under 0.01 deg across the
  // widest image is no camera's).
  if (!(focal_length_px >= 0.0 && focal_length_px <= kMaxFocalLengthPx)) {
    return Fail("focal_length_px", focal_length_px, "must be in [0, 1e9] (0: from hfov_deg)",
                error);
  }
  if (!(fx_px >= 0.0 && fx_px <= kMaxFocalLengthPx)) {
    return Fail("fx_px", fx_px, "must be in [0, 1e9] (0: no calibrated intrinsics)", error);
  }
  const bool calibrated = fx_px > 0.0;
  if (calibrated || fy_px != 0.0 || cx_px != 0.0 || cy_px != 0.0) {
    if (projection != CameraProjection::kPinhole) {
      return Fail("fx_px", fx_px, "calibrated intrinsics need the pinhole projection", error);
    }
    if (!calibrated) return Fail("fx_px", fx_px, "must be > 0 when fy, cx or cy is given", error);
    if (!(fy_px > 0.0 && fy_px <= kMaxFocalLengthPx)) {
      return Fail("fy_px", fy_px, "must be in (0, 1e9]", error);
    }
    if (!(cx_px >= -0.5 && cx_px <= cols - 0.5)) {
      return Fail("cx_px", cx_px, "must lie inside the image, [-0.5, cols - 0.5]", error);
    }
    if (!(cy_px >= -0.5 && cy_px <= rows - 0.5)) {
      return Fail("cy_px", cy_px, "must lie inside the image, [-0.5, rows - 0.5]", error);
    }
  }
  for (size_t i = 0; i < distortion_coefficients.size(); ++i) {
    const double k = distortion_coefficients[i];
    if (!std::isfinite(k)) {
      return Fail("distortion_coefficients[" + std::to_string(i) + "]", k, "must be finite",
                  error);
    }
    if (static_cast<int>(i) >= MaxDistortionCoefficients(distortion) && k != 0.0) {
      return Fail("distortion_coefficients[" + std::to_string(i) + "]", k,
                  std::string("must be 0: the ") + LensDistortionName(distortion) + " model takes " +
                      std::to_string(MaxDistortionCoefficients(distortion)) + " coefficients",
                  error);
    }
  }
  if (distortion != LensDistortion::kNone) {
    if (projection != CameraProjection::kPinhole) {
      return Fail("distortion_coefficients[0]", distortion_coefficients[0],
                  "lens distortion needs the pinhole projection", error);
    }
    // The distorted radius of the farthest corner must be reached before the polynomial folds.
    double fx = fx_px, fy = fy_px, cx = cx_px, cy = cy_px;
    if (!calibrated) {
      fx = fy = focal_length_px > 0.0 ? focal_length_px
                                      : 0.5 * cols / std::tan(0.5 * hfov_deg * kDegToRad);
      cx = 0.5 * cols - 0.5;
      cy = 0.5 * rows - 0.5;
    }
    double corner_radius = 0.0;
    for (const double row : {-0.5, rows - 0.5}) {
      for (const double col : {-0.5, cols - 0.5}) {
        corner_radius = std::max(corner_radius, std::hypot((col - cx) / fx, (row - cy) / fy));
      }
    }
    // Tangential terms shift a point by about 2 |p| r^2 more.
    const double tangential = distortion == LensDistortion::kRadialTangential
                                  ? 3.0 * (std::fabs(distortion_coefficients[2]) +
                                           std::fabs(distortion_coefficients[3])) *
                                        corner_radius * corner_radius
                                  : 0.0;
    double fold = 0.0;
    if (!MonotoneUpTo(distortion, distortion_coefficients, corner_radius + tangential, &fold)) {
      return Fail("distortion_coefficients[0]", distortion_coefficients[0],
                  "the distortion folds back inside the image (not one-to-one at its corners)",
                  error);
    }
  }
  return true;
}

CameraModel::CameraModel(const CameraModelOptions& options) : options_(options) {
  std::string error;
  CHECK(options.IsValid(&error)) << error;
  hfov_rad_ = options.hfov_deg * kDegToRad;
  vfov_rad_ = options.vfov_deg * kDegToRad;
  if (options.fx_px > 0.0) {
    fx_ = options.fx_px, fy_ = options.fy_px, cx_ = options.cx_px, cy_ = options.cy_px;
  } else {
    fx_ = fy_ = options.focal_length_px > 0.0 ? options.focal_length_px
                                              : 0.5 * options.cols / std::tan(0.5 * hfov_rad_);
    cx_ = 0.5 * options.cols - 0.5;
    cy_ = 0.5 * options.rows - 0.5;
  }
  const bool pinhole = options.projection == CameraProjection::kPinhole;
  centred_undistorted_ = !pinhole || (options.distortion == LensDistortion::kNone && fx_ == fy_ &&
                                      cx_ == 0.5 * options.cols - 0.5 &&
                                      cy_ == 0.5 * options.rows - 0.5);
  max_ray_angle_rad_ = kPi;
  if (pinhole) {
    // The fields of view the pinhole actually covers.
    const double mid_row = std::clamp(cy_, -0.5, options.rows - 0.5);
    const double mid_col = std::clamp(cx_, -0.5, options.cols - 0.5);
    hfov_rad_ = std::acos(std::clamp(PixelToRay(mid_row, -0.5).dot(
                                         PixelToRay(mid_row, options.cols - 0.5)),
                                     -1.0, 1.0));
    vfov_rad_ = std::acos(std::clamp(PixelToRay(-0.5, mid_col).dot(
                                         PixelToRay(options.rows - 0.5, mid_col)),
                                     -1.0, 1.0));
  }
  // The image's largest angle from the optical axis, along its border.
  const double rows = options.rows, cols = options.cols;
  for (int edge = 0; edge < 4; ++edge) {
    for (int i = 0; i <= kBorderSamples; ++i) {
      const double f = static_cast<double>(i) / kBorderSamples;
      const double row = edge < 2 ? (edge == 0 ? -0.5 : rows - 0.5) : -0.5 + f * rows;
      const double col = edge < 2 ? -0.5 + f * cols : (edge == 2 ? -0.5 : cols - 0.5);
      max_image_angle_rad_ = std::max(
          max_image_angle_rad_, std::acos(std::clamp(PixelToRay(row, col).x(), -1.0, 1.0)));
    }
  }
  if (pinhole && options.distortion != LensDistortion::kNone) {
    double fold = 0.0;
    (void)MonotoneUpTo(options.distortion, options.distortion_coefficients, 0.0, &fold);
    const double fold_angle_rad =
        options.distortion == LensDistortion::kEquidistant ? fold : std::atan(fold);
    max_ray_angle_rad_ = std::min(kRayAngleMargin * max_image_angle_rad_, fold_angle_rad);
  } else if (pinhole) {
    max_ray_angle_rad_ = 0.5 * kPi;
  }
}

double CameraModel::PixelAngleRad() const {
  if (options_.projection == CameraProjection::kPinhole) return 1.0 / fx_;
  return hfov_rad_ / options_.cols;
}

double CameraModel::DistortRadius(double radius) const {
  const std::array<double, 5>& k = options_.distortion_coefficients;
  if (options_.distortion == LensDistortion::kEquidistant) {
    double theta_d = 0.0, slope = 0.0;
    EquidistantRadius(k, radius, &theta_d, &slope);
    return theta_d;
  }
  if (options_.distortion == LensDistortion::kRadialTangential) {
    double factor = 0.0, d_factor = 0.0;
    RadialFactor(k, radius * radius, &factor, &d_factor);
    return radius * factor;
  }
  return radius;
}

Eigen::Vector2d CameraModel::Distort(const Eigen::Vector2d& ab) const {
  const std::array<double, 5>& k = options_.distortion_coefficients;
  const double a = ab.x(), b = ab.y(), r2 = a * a + b * b;
  switch (options_.distortion) {
    case LensDistortion::kNone:
      return ab;
    case LensDistortion::kRadialTangential: {
      double factor = 0.0, d_factor = 0.0;
      RadialFactor(k, r2, &factor, &d_factor);
      const double p1 = k[2], p2 = k[3];
      return Eigen::Vector2d(a * factor + 2.0 * p1 * a * b + p2 * (r2 + 2.0 * a * a),
                             b * factor + p1 * (r2 + 2.0 * b * b) + 2.0 * p2 * a * b);
    }
    case LensDistortion::kEquidistant: {
      const double r = std::sqrt(r2);
      if (r < 1e-300) return ab;
      return DistortRadius(std::atan(r)) / r * ab;
    }
  }
  return ab;
}

Eigen::Vector2d CameraModel::Undistort(const Eigen::Vector2d& ab_distorted) const {
  const std::array<double, 5>& k = options_.distortion_coefficients;
  switch (options_.distortion) {
    case LensDistortion::kNone:
      return ab_distorted;
    case LensDistortion::kRadialTangential: {
      // Newton's method on Distort(ab) = ab_distorted from ab = ab_distorted.
      const double p1 = k[2], p2 = k[3];
      Eigen::Vector2d ab = ab_distorted;
      for (int i = 0; i < 50; ++i) {
        const double a = ab.x(), b = ab.y(), r2 = a * a + b * b;
        double factor = 0.0, d_factor = 0.0;
        RadialFactor(k, r2, &factor, &d_factor);
        const Eigen::Vector2d residual = Distort(ab) - ab_distorted;
        Eigen::Matrix2d jacobian;
        jacobian(0, 0) = factor + 2.0 * a * a * d_factor + 2.0 * p1 * b + 6.0 * p2 * a;
        jacobian(0, 1) = 2.0 * a * b * d_factor + 2.0 * p1 * a + 2.0 * p2 * b;
        jacobian(1, 0) = jacobian(0, 1);
        jacobian(1, 1) = factor + 2.0 * b * b * d_factor + 6.0 * p1 * b + 2.0 * p2 * a;
        const Eigen::Vector2d step = jacobian.partialPivLu().solve(residual);
        if (!step.allFinite()) break;
        ab -= step;
        if (step.norm() < 1e-15 * (1.0 + ab.norm())) break;
      }
      return ab;
    }
    case LensDistortion::kEquidistant: {
      const double theta_d = ab_distorted.norm();
      if (theta_d < 1e-300) return ab_distorted;
      return std::tan(InverseEquidistant(k, theta_d)) / theta_d * ab_distorted;
    }
  }
  return ab_distorted;
}

Eigen::Vector3d CameraModel::PixelToRay(double row, double col) const {
  if (options_.projection == CameraProjection::kPinhole) {
    const Eigen::Vector2d ab_distorted((col - cx_) / fx_, (row - cy_) / fy_);
    // The ray in OpenCV's axes (x right, y down, z forward), then ours.
    Eigen::Vector3d ray_cv;
    if (options_.distortion == LensDistortion::kEquidistant) {
      const double theta_d = ab_distorted.norm();
      const double theta = InverseEquidistant(options_.distortion_coefficients, theta_d);
      const double s = theta_d > 1e-300 ? std::sin(theta) / theta_d : 1.0;
      ray_cv = Eigen::Vector3d(s * ab_distorted.x(), s * ab_distorted.y(), std::cos(theta));
    } else {
      const Eigen::Vector2d ab = Undistort(ab_distorted);
      ray_cv = Eigen::Vector3d(ab.x(), ab.y(), 1.0);
    }
    return OurFromOpenCvAxes(ray_cv).normalized();
  }
  const double u = 0.5 * options_.cols - (col + 0.5);  // to the left of the centre [px]
  const double v = 0.5 * options_.rows - (row + 0.5);  // above the centre [px]
  const double azimuth_rad = u * hfov_rad_ / options_.cols;
  const double elevation_rad = v * vfov_rad_ / options_.rows;
  return Eigen::Vector3d(std::cos(elevation_rad) * std::cos(azimuth_rad),
                         std::cos(elevation_rad) * std::sin(azimuth_rad),
                         std::sin(elevation_rad));
}

bool CameraModel::RayToPixel(const Eigen::Vector3d& ray_camera, double* row, double* col) const {
  return ProjectRay(ray_camera, row, col) && *col >= -0.5 && *col <= options_.cols - 0.5 &&
         *row >= -0.5 && *row <= options_.rows - 0.5;
}

bool CameraModel::ProjectRay(const Eigen::Vector3d& ray_camera, double* row, double* col) const {
  if (options_.projection == CameraProjection::kPinhole) {
    const Eigen::Vector3d ray_cv = OpenCvFromOurAxes(ray_camera);
    const double off_axis = std::hypot(ray_cv.x(), ray_cv.y());
    const double angle_rad = std::atan2(off_axis, ray_cv.z());
    if (!(angle_rad <= max_ray_angle_rad_) || !(off_axis > 0.0 || ray_cv.z() > 0.0)) {
      return false;  // beyond the lens's field, or a zero or NaN ray
    }
    Eigen::Vector2d ab_distorted;
    if (options_.distortion == LensDistortion::kEquidistant) {
      const double theta_d = DistortRadius(angle_rad);
      ab_distorted = off_axis > 0.0 ? Eigen::Vector2d(theta_d * ray_cv.x() / off_axis,
                                                      theta_d * ray_cv.y() / off_axis)
                                    : Eigen::Vector2d::Zero();
    } else {
      if (!(ray_cv.z() > 0.0)) return false;
      ab_distorted = Distort(Eigen::Vector2d(ray_cv.x() / ray_cv.z(), ray_cv.y() / ray_cv.z()));
    }
    *col = fx_ * ab_distorted.x() + cx_;
    *row = fy_ * ab_distorted.y() + cy_;
    return true;
  }
  const double norm = ray_camera.norm();
  if (!(norm > 0.0)) return false;
  const double azimuth_rad = std::atan2(ray_camera.y(), ray_camera.x());
  const double elevation_rad = std::asin(std::clamp(ray_camera.z() / norm, -1.0, 1.0));
  const double u = azimuth_rad * options_.cols / hfov_rad_;
  const double v = elevation_rad * options_.rows / vfov_rad_;
  *col = 0.5 * options_.cols - u - 0.5;
  *row = 0.5 * options_.rows - v - 0.5;
  return true;
}

bool CameraModel::ProjectRayWithJacobian(const Eigen::Vector3d& ray_camera, double* row,
                                         double* col,
                                         Eigen::Matrix<double, 2, 3>* d_pixel_d_ray) const {
  if (!ProjectRay(ray_camera, row, col)) return false;
  if (options_.projection == CameraProjection::kPinhole) {
    constexpr double kStep = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d moved = ray_camera;
      moved[k] += kStep;
      double moved_row = 0.0, moved_col = 0.0;
      if (!ProjectRay(moved, &moved_row, &moved_col)) return false;
      (*d_pixel_d_ray)(0, k) = (moved_row - *row) / kStep;
      (*d_pixel_d_ray)(1, k) = (moved_col - *col) / kStep;
    }
    return true;
  }
  // col = cols / 2 - atan2(y, x) cols / hfov - 1/2, row = rows / 2 - asin(z / n) rows / vfov - 1/2:
  // d atan2(y, x) = (-y, x, 0) / rho^2, d asin(z / n) = (-z x, -z y, rho^2) / (n^2 rho), with
  // rho^2 = x^2 + y^2 and n^2 = rho^2 + z^2.
  const double x = ray_camera.x(), y = ray_camera.y(), z = ray_camera.z();
  const double rho_sq = x * x + y * y;
  if (!(rho_sq > 0.0)) return false;
  const double rho = std::sqrt(rho_sq);
  const double n_sq = rho_sq + z * z;
  const double col_scale = -options_.cols / hfov_rad_ / rho_sq;
  const double row_scale = -options_.rows / vfov_rad_ / (n_sq * rho);
  d_pixel_d_ray->row(0) << row_scale * -z * x, row_scale * -z * y, row_scale * rho_sq;
  d_pixel_d_ray->row(1) << col_scale * -y, col_scale * x, 0.0;
  return true;
}

}  // namespace orientrack::camera
