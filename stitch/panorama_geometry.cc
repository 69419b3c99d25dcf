#include "stitch/panorama_geometry.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

#include "core/units.h"

namespace orientrack::stitch {
namespace {
}  // namespace

const char* PanoramaProjectionName(PanoramaProjection projection) {
  switch (projection) {
    case PanoramaProjection::kEquirectangular: return "equirectangular";
    case PanoramaProjection::kCylindrical: return "cylindrical";
  }
  return "unknown";
}

bool ParsePanoramaProjection(const std::string& name, PanoramaProjection* projection) {
  if (name == "equirectangular") {
    *projection = PanoramaProjection::kEquirectangular;
  } else if (name == "cylindrical") {
    *projection = PanoramaProjection::kCylindrical;
  } else {
    return false;
  }
  return true;
}

PanoramaGeometry::PanoramaGeometry(PanoramaProjection projection, int width_px,
                                   double max_elevation_rad)
    : projection_(projection),
      width_px_(width_px),
      max_elevation_rad_(projection == PanoramaProjection::kCylindrical ? max_elevation_rad
                                                                        : 0.5 * kPi),
      tan_max_elevation_(std::tan(max_elevation_rad)) {
  CHECK(width_px >= 8 && width_px % 2 == 0) << width_px;
  if (projection == PanoramaProjection::kCylindrical) {
    CHECK(max_elevation_rad > 0.0 && max_elevation_rad < 0.5 * kPi) << max_elevation_rad;
    height_px_ = std::max(2, static_cast<int>(std::lround(width_px * tan_max_elevation_ / kPi)));
  } else {
    height_px_ = width_px / 2;
  }
  cos_azimuth_.resize(width_px_);
  sin_azimuth_.resize(width_px_);
  for (int j = 0; j < width_px_; ++j) {
    const double azimuth_rad = AzimuthOfColumn(j + 0.5);
    cos_azimuth_[j] = static_cast<float>(std::cos(azimuth_rad));
    sin_azimuth_[j] = static_cast<float>(std::sin(azimuth_rad));
  }
  cos_elevation_.resize(height_px_);
  sin_elevation_.resize(height_px_);
  for (int i = 0; i < height_px_; ++i) {
    const double elevation_rad = ElevationOfRow(i + 0.5);
    cos_elevation_[i] = static_cast<float>(std::cos(elevation_rad));
    sin_elevation_[i] = static_cast<float>(std::sin(elevation_rad));
  }
}

double PanoramaGeometry::ColumnOfAzimuth(double azimuth_rad) const {
  return (kPi - azimuth_rad) / (2.0 * kPi) * width_px_;
}

double PanoramaGeometry::AzimuthOfColumn(double u) const {
  return kPi - u * 2.0 * kPi / width_px_;
}

double PanoramaGeometry::RowOfElevation(double elevation_rad) const {
  if (projection_ == PanoramaProjection::kCylindrical) {
    if (elevation_rad >= 0.5 * kPi) return -1e9;
    if (elevation_rad <= -0.5 * kPi) return 1e9;
    return (tan_max_elevation_ - std::tan(elevation_rad)) / (2.0 * tan_max_elevation_) *
           height_px_;
  }
  return (0.5 * kPi - elevation_rad) / kPi * height_px_;
}

double PanoramaGeometry::ElevationOfRow(double v) const {
  if (projection_ == PanoramaProjection::kCylindrical) {
    return std::atan(tan_max_elevation_ - v * 2.0 * tan_max_elevation_ / height_px_);
  }
  return 0.5 * kPi - v * kPi / height_px_;
}

Eigen::Vector3d PanoramaGeometry::RayOfPixel(double u, double v) const {
  const double azimuth_rad = AzimuthOfColumn(u);
  const double elevation_rad = ElevationOfRow(v);
  return Eigen::Vector3d(std::cos(elevation_rad) * std::cos(azimuth_rad),
                         std::cos(elevation_rad) * std::sin(azimuth_rad),
                         std::sin(elevation_rad));
}

bool PanoramaGeometry::PixelOfRay(const Eigen::Vector3d& ray_world, double* u, double* v) const {
  const double norm = ray_world.norm();
  if (!(norm > 0.0)) return false;
  const double azimuth_rad = std::atan2(ray_world.y(), ray_world.x());
  const double elevation_rad = std::asin(std::clamp(ray_world.z() / norm, -1.0, 1.0));
  *u = ColumnOfAzimuth(azimuth_rad);
  if (*u >= width_px_) *u -= width_px_;
  *v = RowOfElevation(elevation_rad);
  return *v >= 0.0 && *v <= height_px_;
}

}  // namespace orientrack::stitch
