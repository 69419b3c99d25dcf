#include "stitch/camera_model.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

#include "core/option_error.h"
#include "core/units.h"

namespace orientrack::stitch {
namespace {


bool Fail(const std::string& field, double value, const char* rule, std::string* error) {
  return FailOption("CameraModelOptions", field, value, rule, error);
}

}  // namespace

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

bool CameraModelOptions::IsValid(std::string* error) const {
  if (rows < 2 || rows > 100000) return Fail("rows", rows, "must be in [2, 100000]", error);
  if (cols < 2 || cols > 100000) return Fail("cols", cols, "must be in [2, 100000]", error);
  if (!(hfov_deg > 0.0 && hfov_deg < 180.0)) {
    return Fail("hfov_deg", hfov_deg, "must be in (0, 180)", error);
  }
  if (!(vfov_deg > 0.0 && vfov_deg < 180.0)) {
    return Fail("vfov_deg", vfov_deg, "must be in (0, 180)", error);
  }
  if (!(focal_length_px >= 0.0) || !std::isfinite(focal_length_px)) {
    return Fail("focal_length_px", focal_length_px, "must be >= 0 (0: from hfov_deg)", error);
  }
  return true;
}

CameraModel::CameraModel(const CameraModelOptions& options) : options_(options) {
  std::string error;
  CHECK(options.IsValid(&error)) << error;
  hfov_rad_ = options.hfov_deg * kDegToRad;
  vfov_rad_ = options.vfov_deg * kDegToRad;
  focal_length_px_ = options.focal_length_px > 0.0
                         ? options.focal_length_px
                         : 0.5 * options.cols / std::tan(0.5 * hfov_rad_);
  if (options.projection == CameraProjection::kPinhole) {
    // The fields of view the pinhole actually covers.
    hfov_rad_ = 2.0 * std::atan(0.5 * options.cols / focal_length_px_);
    vfov_rad_ = 2.0 * std::atan(0.5 * options.rows / focal_length_px_);
  }
}

double CameraModel::PixelAngleRad() const {
  if (options_.projection == CameraProjection::kPinhole) return 1.0 / focal_length_px_;
  return hfov_rad_ / options_.cols;
}

Eigen::Vector3d CameraModel::PixelToRay(double row, double col) const {
  const double u = 0.5 * options_.cols - (col + 0.5);  // to the left of the centre [px]
  const double v = 0.5 * options_.rows - (row + 0.5);  // above the centre [px]
  if (options_.projection == CameraProjection::kPinhole) {
    return Eigen::Vector3d(focal_length_px_, u, v).normalized();
  }
  const double azimuth_rad = u * hfov_rad_ / options_.cols;
  const double elevation_rad = v * vfov_rad_ / options_.rows;
  return Eigen::Vector3d(std::cos(elevation_rad) * std::cos(azimuth_rad),
                         std::cos(elevation_rad) * std::sin(azimuth_rad),
                         std::sin(elevation_rad));
}

bool CameraModel::RayToPixel(const Eigen::Vector3d& ray_camera, double* row, double* col) const {
  double u = 0.0, v = 0.0;
  if (options_.projection == CameraProjection::kPinhole) {
    if (!(ray_camera.x() > 0.0)) return false;
    u = focal_length_px_ * ray_camera.y() / ray_camera.x();
    v = focal_length_px_ * ray_camera.z() / ray_camera.x();
  } else {
    const double norm = ray_camera.norm();
    if (!(norm > 0.0)) return false;
    const double azimuth_rad = std::atan2(ray_camera.y(), ray_camera.x());
    const double elevation_rad = std::asin(std::clamp(ray_camera.z() / norm, -1.0, 1.0));
    u = azimuth_rad * options_.cols / hfov_rad_;
    v = elevation_rad * options_.rows / vfov_rad_;
  }
  *col = 0.5 * options_.cols - u - 0.5;
  *row = 0.5 * options_.rows - v - 0.5;
  return *col >= -0.5 && *col <= options_.cols - 0.5 && *row >= -0.5 &&
         *row <= options_.rows - 0.5;
}

}  // namespace orientrack::stitch
