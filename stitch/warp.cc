#include "stitch/warp.h"

#include <algorithm>
#include <cmath>

#include "stitch/fast_math.h"

namespace orientrack::stitch::detail {
namespace {
constexpr int kBoundarySamplesPerEdge = 64;
constexpr double kMarginPx = 3.0;
}  // namespace

Footprint ComputeFootprint(const CameraModel& camera, const PanoramaGeometry& geometry,
                           const Eigen::Matrix3d& R_world_camera) {
  const int width = geometry.width_px(), height = geometry.height_px();
  const double rows = camera.rows(), cols = camera.cols();
  double u_center = 0.0, v_unused = 0.0;
  geometry.PixelOfRay(R_world_camera * camera.PixelToRay(0.5 * rows - 0.5, 0.5 * cols - 0.5),
                      &u_center, &v_unused);
  double du_min = 1e18, du_max = -1e18, v_min = 1e18, v_max = -1e18;
  double max_abs_elevation_rad = 0.0;
  for (int edge = 0; edge < 4; ++edge) {
    for (int i = 0; i <= kBoundarySamplesPerEdge; ++i) {
      const double f = static_cast<double>(i) / kBoundarySamplesPerEdge;
      double row = 0.0, col = 0.0;
      switch (edge) {
        case 0: row = -0.5; col = -0.5 + f * cols; break;
        case 1: row = rows - 0.5; col = -0.5 + f * cols; break;
        case 2: row = -0.5 + f * rows; col = -0.5; break;
        default: row = -0.5 + f * rows; col = cols - 0.5; break;
      }
      const Eigen::Vector3d ray_world = R_world_camera * camera.PixelToRay(row, col);
      const double azimuth_rad = std::atan2(ray_world.y(), ray_world.x());
      const double elevation_rad = std::asin(std::clamp(ray_world.z(), -1.0, 1.0));
      max_abs_elevation_rad = std::max(max_abs_elevation_rad, std::fabs(elevation_rad));
      double du = geometry.ColumnOfAzimuth(azimuth_rad) - u_center;
      du -= width * std::round(du / width);  // unwrap around the centre column
      du_min = std::min(du_min, du);
      du_max = std::max(du_max, du);
      const double v = geometry.RowOfElevation(elevation_rad);
      v_min = std::min(v_min, v);
      v_max = std::max(v_max, v);
    }
  }
  // A pole inside the image: every column, and the rows up to the pole.
  double unused_row = 0.0, unused_col = 0.0;
  const Eigen::Matrix3d R_camera_world = R_world_camera.transpose();
  const bool north_inside =
      camera.RayToPixel(R_camera_world * Eigen::Vector3d::UnitZ(), &unused_row, &unused_col);
  const bool south_inside =
      camera.RayToPixel(R_camera_world * -Eigen::Vector3d::UnitZ(), &unused_row, &unused_col);
  Footprint footprint;
  if (north_inside) v_min = -1e9;
  if (south_inside) v_max = 1e9;
  // The boundary bulges between samples, most in azimuth near the poles.
  const double margin_u =
      kMarginPx + kMarginPx / std::max(std::cos(max_abs_elevation_rad), 1e-3);
  footprint.row_begin = static_cast<int>(std::clamp(std::floor(v_min - kMarginPx), 0.0,
                                                    static_cast<double>(height)));
  footprint.row_end = static_cast<int>(std::clamp(std::ceil(v_max + kMarginPx), 0.0,
                                                  static_cast<double>(height)));
  const double u_begin = std::floor(u_center + du_min - margin_u);
  const double u_end = std::ceil(u_center + du_max + margin_u);
  if (north_inside || south_inside || u_end - u_begin >= width) {
    footprint.col_begin = 0;
    footprint.col_end = width;
  } else {
    footprint.col_begin = static_cast<int>(u_begin);
    footprint.col_end = static_cast<int>(u_end);
  }
  return footprint;
}

void MapRowSegment(const CameraModel& camera, const PanoramaGeometry& geometry,
                   const FrameWarp& warp, int v, int col_begin, int col_end,
                   RowSamples* samples, bool keep_outside) {
  const int n = col_end - col_begin;
  if (static_cast<int>(samples->col.size()) < n) {
    samples->col.resize(n);
    samples->row.resize(n);
    samples->index.resize(n);
    samples->inside.resize(n);
  }
  const float* R = warp.R_camera_world;
  const float ce = geometry.cos_elevation()[v], se = geometry.sin_elevation()[v];
  // camera ray = R_camera_world * (ce ca, ce sa, se): per-row constants first.
  const float ax = ce * R[0], bx = ce * R[1], zx = se * R[2];
  const float ay = ce * R[3], by = ce * R[4], zy = se * R[5];
  const float az = ce * R[6], bz = ce * R[7], zz = se * R[8];
  const float* __restrict ca = geometry.cos_azimuth().data() + col_begin;
  const float* __restrict sa = geometry.sin_azimuth().data() + col_begin;
  float* __restrict out_col = samples->col.data();
  float* __restrict out_row = samples->row.data();
  const float rows = static_cast<float>(camera.rows()), cols = static_cast<float>(camera.cols());
  const float col0 = 0.5f * cols - 0.5f, row0 = 0.5f * rows - 0.5f;
  const float max_col = cols - 0.5f, max_row = rows - 0.5f;
  if (camera.projection() == CameraProjection::kPinhole) {
    const float f = static_cast<float>(camera.focal_length_px());
    for (int i = 0; i < n; ++i) {
      const float x = ax * ca[i] + bx * sa[i] + zx;
      const float y = ay * ca[i] + by * sa[i] + zy;
      const float z = az * ca[i] + bz * sa[i] + zz;
      const float inv_x = x > 1e-6f ? f / x : 0.0f;
      out_col[i] = x > 1e-6f ? col0 - y * inv_x : -1e9f;
      out_row[i] = row0 - z * inv_x;
    }
  } else {
    const float col_per_rad = static_cast<float>(camera.cols() / camera.hfov_rad());
    const float row_per_rad = static_cast<float>(camera.rows() / camera.vfov_rad());
    for (int i = 0; i < n; ++i) {
      const float x = ax * ca[i] + bx * sa[i] + zx;
      const float y = ay * ca[i] + by * sa[i] + zy;
      const float z = az * ca[i] + bz * sa[i] + zz;
      const float azimuth = FastAtan2(y, x);
      const float elevation = FastAtan2(z, std::sqrt(x * x + y * y));
      out_col[i] = col0 - azimuth * col_per_rad;
      out_row[i] = row0 - elevation * row_per_rad;
    }
  }
  if (keep_outside) {
    for (int i = 0; i < n; ++i) {
      const float c = out_col[i], r = out_row[i];
      samples->inside[i] = c >= -0.5f && c <= max_col && r >= -0.5f && r <= max_row;
      out_col[i] = std::min(std::max(c, 0.0f), max_col - 0.5f);
      out_row[i] = std::min(std::max(r, 0.0f), max_row - 0.5f);
      samples->index[i] = col_begin + i;
    }
    samples->count = n;
    return;
  }
  // Compact the samples that land inside the image.
  int count = 0;
  for (int i = 0; i < n; ++i) {
    const float c = out_col[i], r = out_row[i];
    if (c >= -0.5f && c <= max_col && r >= -0.5f && r <= max_row) {
      out_col[count] = c;
      out_row[count] = r;
      samples->index[count] = col_begin + i;
      ++count;
    }
  }
  samples->count = count;
}

}  // namespace orientrack::stitch::detail
