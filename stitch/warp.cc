#include "stitch/warp.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "camera/fast_math.h"
#include "core/units.h"

namespace orientrack::stitch::detail {
namespace {
constexpr int kBoundarySamplesPerEdge = 64;
constexpr double kMarginPx = 3.0;
// Interpolation only where the camera ray is within ~75 deg of the optical axis: the mapping is
// smooth there (no atan2 branch cut, no pole of the camera's elevation).
constexpr float kSmoothMinX = 0.25f;

// The exact mapping of one panorama row into the camera, per (frame, row) constants:
// camera ray = R_camera_world * (ce ca, ce sa, se).
struct RowMapping {
  float ax, bx, zx, ay, by, zy, az, bz, zz;
  float col0, row0;          // camera coordinates of the optical axis (pinhole: cx, cy)
  float col_per_rad = 0.0f;  // equiangular
  float row_per_rad = 0.0f;
  float fx = 0.0f, fy = 0.0f;  // pinhole
  const camera::CameraModel* camera = nullptr;  // distorted pinhole: mapped exactly, in double
};

// How a camera ray becomes pixel coordinates.
enum class MappingKind { kEquiangular, kPinhole, kDistorted };

MappingKind KindOf(const camera::CameraModel& camera) {
  if (camera.projection() == camera::CameraProjection::kEquiangular) return MappingKind::kEquiangular;
  return camera.distortion() == camera::LensDistortion::kNone ? MappingKind::kPinhole
                                                      : MappingKind::kDistorted;
}

RowMapping MakeRowMapping(const camera::CameraModel& camera, const PanoramaGeometry& geometry,
                          const FrameWarp& warp, int v) {
  const float* R = warp.R_camera_world;
  const float ce = geometry.cos_elevation()[v], se = geometry.sin_elevation()[v];
  RowMapping m;
  m.ax = ce * R[0], m.bx = ce * R[1], m.zx = se * R[2];
  m.ay = ce * R[3], m.by = ce * R[4], m.zy = se * R[5];
  m.az = ce * R[6], m.bz = ce * R[7], m.zz = se * R[8];
  const float rows = static_cast<float>(camera.rows()), cols = static_cast<float>(camera.cols());
  m.col0 = 0.5f * cols - 0.5f;
  m.row0 = 0.5f * rows - 0.5f;
  if (camera.projection() == camera::CameraProjection::kPinhole) {
    m.fx = static_cast<float>(camera.fx_px());
    m.fy = static_cast<float>(camera.fy_px());
    m.col0 = static_cast<float>(camera.cx_px());
    m.row0 = static_cast<float>(camera.cy_px());
    m.camera = &camera;
  } else {
    m.col_per_rad = static_cast<float>(camera.cols() / camera.hfov_rad());
    m.row_per_rad = static_cast<float>(camera.rows() / camera.vfov_rad());
  }
  return m;
}

// One column (cos, sin of its azimuth): camera (row, col) and the unit camera ray's x.
inline void MapEquiangular(const RowMapping& m, float ca, float sa, float* row, float* col,
                           float* x_out) {
  const float x = m.ax * ca + m.bx * sa + m.zx;
  const float y = m.ay * ca + m.by * sa + m.zy;
  const float z = m.az * ca + m.bz * sa + m.zz;
  const float azimuth = camera::detail::FastAtan2(y, x);
  const float elevation = camera::detail::FastAtan2(z, std::sqrt(x * x + y * y));
  *col = m.col0 - azimuth * m.col_per_rad;
  *row = m.row0 - elevation * m.row_per_rad;
  *x_out = x;
}

inline void MapPinhole(const RowMapping& m, float ca, float sa, float* row, float* col,
                       float* x_out) {
  const float x = m.ax * ca + m.bx * sa + m.zx;
  const float y = m.ay * ca + m.by * sa + m.zy;
  const float z = m.az * ca + m.bz * sa + m.zz;
  const float inv_x = x > 1e-6f ? 1.0f / x : 0.0f;
  *col = x > 1e-6f ? m.col0 - m.fx * y * inv_x : -1e9f;
  *row = m.row0 - m.fy * z * inv_x;
  *x_out = x;
}

// Lens distortion: the camera model's own projection (outside its valid field: far outside).
inline void MapDistorted(const RowMapping& m, float ca, float sa, float* row, float* col,
                         float* x_out) {
  const float x = m.ax * ca + m.bx * sa + m.zx;
  const float y = m.ay * ca + m.by * sa + m.zy;
  const float z = m.az * ca + m.bz * sa + m.zz;
  double r = -1e9, c = -1e9;
  if (!m.camera->ProjectRay(Eigen::Vector3d(x, y, z), &r, &c)) r = c = -1e9;
  *row = static_cast<float>(r);
  *col = static_cast<float>(c);
  *x_out = x;
}

// Columns [0, n) given by their cos, sin of azimuth (separate functions so that the compiler
// sees the restrict-qualified arrays and vectorises).
void MapColumnsEquiangular(const RowMapping m, int n, const float* __restrict ca,
                           const float* __restrict sa, float* __restrict row,
                           float* __restrict col, float* __restrict x) {
  for (int i = 0; i < n; ++i) MapEquiangular(m, ca[i], sa[i], &row[i], &col[i], &x[i]);
}

void MapColumnsPinhole(const RowMapping m, int n, const float* __restrict ca,
                       const float* __restrict sa, float* __restrict row, float* __restrict col,
                       float* __restrict x) {
  for (int i = 0; i < n; ++i) MapPinhole(m, ca[i], sa[i], &row[i], &col[i], &x[i]);
}

void MapColumns(MappingKind kind, const RowMapping& m, int n, const float* ca, const float* sa,
                float* row, float* col, float* x) {
  switch (kind) {
    case MappingKind::kEquiangular: MapColumnsEquiangular(m, n, ca, sa, row, col, x); break;
    case MappingKind::kPinhole: MapColumnsPinhole(m, n, ca, sa, row, col, x); break;
    case MappingKind::kDistorted:
      for (int i = 0; i < n; ++i) MapDistorted(m, ca[i], sa[i], &row[i], &col[i], &x[i]);
      break;
  }
}

inline void MapOne(const RowMapping& m, MappingKind kind, float ca, float sa, float* row,
                   float* col, float* x) {
  switch (kind) {
    case MappingKind::kEquiangular: MapEquiangular(m, ca, sa, row, col, x); break;
    case MappingKind::kPinhole: MapPinhole(m, ca, sa, row, col, x); break;
    case MappingKind::kDistorted: MapDistorted(m, ca, sa, row, col, x); break;
  }
}

// Room for n samples, plus 4 so that AccumulateRowSamples may read whole groups of 4.
void ReserveSamples(int n, RowSamples* samples) {
  if (static_cast<int>(samples->col.size()) < n + 4) {
    samples->col.resize(n + 4);
    samples->row.resize(n + 4);
    samples->index.resize(n + 4);
    samples->inside.resize(n + 4);
  }
}

}  // namespace

FrameWarp MakeFrameWarp(const Eigen::Quaterniond& q_world_body, const uint8_t* rgb,
                        const camera::CameraModel& camera, const PanoramaGeometry& geometry) {
  FrameWarp warp;
  const Eigen::Matrix3d R_world_camera = q_world_body.normalized().toRotationMatrix();
  const Eigen::Matrix3d R_camera_world = R_world_camera.transpose();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      warp.R_camera_world[3 * i + j] = static_cast<float>(R_camera_world(i, j));
    }
  }
  warp.rgb = rgb;
  warp.footprint = ComputeFootprint(camera, geometry, R_world_camera);
  // The image lies within the cone of its corner ray; a piece of a row is at most
  // kKnotSpacingPx columns long, i.e. spans at most that many column angles on the sphere.
  const double corner_angle_rad = camera.MaxImageAngleRad();
  const double piece_angle_rad = kKnotSpacingPx * 2.0 * kPi / geometry.width_px();
  const double skip_angle_rad = corner_angle_rad + piece_angle_rad + 1e-3;
  warp.skip_below_x = skip_angle_rad < kPi ? static_cast<float>(std::cos(skip_angle_rad)) : -2.0f;
  return warp;
}


Footprint ComputeFootprint(const camera::CameraModel& camera, const PanoramaGeometry& geometry,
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

void MapRowSegment(const camera::CameraModel& camera, const PanoramaGeometry& geometry,
                   const FrameWarp& warp, int v, int col_begin, int col_end,
                   RowSamples* samples, bool keep_outside) {
  const int n = col_end - col_begin;
  ReserveSamples(n, samples);
  const RowMapping m = MakeRowMapping(camera, geometry, warp, v);
  const float* ca = geometry.cos_azimuth().data() + col_begin;
  const float* sa = geometry.sin_azimuth().data() + col_begin;
  float* out_col = samples->col.data();
  float* out_row = samples->row.data();
  const float max_col = camera.cols() - 0.5f, max_row = camera.rows() - 0.5f;
  if (static_cast<int>(samples->ray_x.size()) < n) samples->ray_x.resize(n);
  MapColumns(KindOf(camera), m, n, ca, sa, out_row, out_col, samples->ray_x.data());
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

void MapRowSegmentFast(const camera::CameraModel& camera, const PanoramaGeometry& geometry,
                       const FrameWarp& warp, int v, int col_begin, int col_end,
                       RowSamples* samples, bool keep_outside) {
  const int n = col_end - col_begin;
  if (n < 3 * kKnotSpacingPx) {
    MapRowSegment(camera, geometry, warp, v, col_begin, col_end, samples, keep_outside);
    return;
  }
  ReserveSamples(n, samples);
  // Knots at col_begin + j * kKnotSpacingPx and at the last column.
  const int num_knots = (n - 1 + kKnotSpacingPx - 1) / kKnotSpacingPx + 1;
  if (static_cast<int>(samples->knot_u.size()) < num_knots) {
    for (std::vector<float>* knot :
         {&samples->knot_row, &samples->knot_col, &samples->knot_x, &samples->knot_ca,
          &samples->knot_sa, &samples->knot_curvature}) {
      knot->resize(num_knots);
    }
    samples->knot_u.resize(num_knots);
  }
  int* __restrict knot_u = samples->knot_u.data();
  float* __restrict knot_row = samples->knot_row.data();
  float* __restrict knot_col = samples->knot_col.data();
  float* __restrict knot_x = samples->knot_x.data();
  float* __restrict knot_ca = samples->knot_ca.data();
  float* __restrict knot_sa = samples->knot_sa.data();
  float* __restrict knot_curvature = samples->knot_curvature.data();
  const float* ca = geometry.cos_azimuth().data();
  const float* sa = geometry.sin_azimuth().data();
  for (int j = 0; j < num_knots; ++j) {
    knot_u[j] = std::min(col_begin + j * kKnotSpacingPx, col_end - 1);
    knot_ca[j] = ca[knot_u[j]];
    knot_sa[j] = sa[knot_u[j]];
  }
  const RowMapping m = MakeRowMapping(camera, geometry, warp, v);
  const MappingKind kind = KindOf(camera);
  MapColumns(kind, m, num_knots, knot_ca, knot_sa, knot_row, knot_col, knot_x);
  // Second derivative along the row [px / px^2] at the inner knots; linear interpolation over a
  // piece of h columns errs by about |f''| h^2 / 8.
  for (int j = 1; j + 1 < num_knots; ++j) {
    const float h1 = static_cast<float>(knot_u[j] - knot_u[j - 1]);
    const float h2 = static_cast<float>(knot_u[j + 1] - knot_u[j]);
    const float scale = 2.0f / (h1 + h2);
    const float d2_row = scale * ((knot_row[j + 1] - knot_row[j]) / h2 -
                                  (knot_row[j] - knot_row[j - 1]) / h1);
    const float d2_col = scale * ((knot_col[j + 1] - knot_col[j]) / h2 -
                                  (knot_col[j] - knot_col[j - 1]) / h1);
    knot_curvature[j] = std::max(std::fabs(d2_row), std::fabs(d2_col));
  }
  knot_curvature[0] = knot_curvature[1];
  knot_curvature[num_knots - 1] = knot_curvature[num_knots - 2];

  const float max_col = camera.cols() - 0.5f, max_row = camera.rows() - 0.5f;
  // Interpolated positions this far inside / outside the border are decided without a re-map.
  const float in_lo = -0.5f + kBorderBandPx, in_col_hi = max_col - kBorderBandPx,
              in_row_hi = max_row - kBorderBandPx;
  const float out_lo = -0.5f - kBorderBandPx, out_col_hi = max_col + kBorderBandPx,
              out_row_hi = max_row + kBorderBandPx;
  float* __restrict out_col = samples->col.data();
  float* __restrict out_row = samples->row.data();
  int* __restrict out_index = samples->index.data();
  uint8_t* __restrict out_inside = samples->inside.data();
  int count = 0;
  auto emit = [&](int u, float r, float c, bool inside) {
    if (keep_outside) {
      const int i = u - col_begin;
      out_inside[i] = inside;
      out_col[i] = std::min(std::max(c, 0.0f), max_col - 0.5f);
      out_row[i] = std::min(std::max(r, 0.0f), max_row - 0.5f);
      out_index[i] = u;
    } else if (inside) {
      out_col[count] = c;
      out_row[count] = r;
      out_index[count] = u;
      ++count;
    }
  };
  auto emit_exact = [&](int u) {
    float r = 0.0f, c = 0.0f, x = 0.0f;
    MapOne(m, kind, ca[u], sa[u], &r, &c, &x);
    emit(u, r, c, c >= -0.5f && c <= max_col && r >= -0.5f && r <= max_row);
  };
  // Pixels [u0, u_end) on the line from (r0, c0) at u0 to (r1, c1) at u0 + h.
  auto interpolate = [&](int u0, int u_end, float r0, float c0, float r1, float c1, int h) {
    const float r_min = std::min(r0, r1), r_max = std::max(r0, r1);
    const float c_min = std::min(c0, c1), c_max = std::max(c0, c1);
    if (!keep_outside &&
        (r_max < -1.5f || r_min > max_row + 1.0f || c_max < -1.5f || c_min > max_col + 1.0f)) {
      return;  // the piece stays more than a pixel outside the image
    }
    const float inv_h = h == kKnotSpacingPx ? 1.0f / kKnotSpacingPx : 1.0f / h;
    const float dr = (r1 - r0) * inv_h, dc = (c1 - c0) * inv_h;
    const bool all_inside =
        r_min >= in_lo && r_max <= in_row_hi && c_min >= in_lo && c_max <= in_col_hi;
    if (all_inside && !keep_outside) {
#if defined(__SSE2__)
      // Four at a time; up to 3 samples past the piece are written and then overwritten or
      // left beyond `count` (the arrays are padded by 4).
      const __m128 step = _mm_set_ps(3.0f, 2.0f, 1.0f, 0.0f);
      const __m128 dr4 = _mm_set1_ps(dr), dc4 = _mm_set1_ps(dc);
      for (int u = u0; u < u_end; u += 4) {
        const __m128 t = _mm_add_ps(_mm_set1_ps(static_cast<float>(u - u0)), step);
        _mm_storeu_ps(out_col + count + (u - u0), _mm_add_ps(_mm_set1_ps(c0), _mm_mul_ps(t, dc4)));
        _mm_storeu_ps(out_row + count + (u - u0), _mm_add_ps(_mm_set1_ps(r0), _mm_mul_ps(t, dr4)));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out_index + count + (u - u0)),
                         _mm_add_epi32(_mm_set1_epi32(u), _mm_set_epi32(3, 2, 1, 0)));
      }
      count += u_end - u0;
#else
      for (int u = u0; u < u_end; ++u) {
        const float t = static_cast<float>(u - u0);
        out_col[count] = c0 + t * dc;
        out_row[count] = r0 + t * dr;
        out_index[count] = u;
        ++count;
      }
#endif
      return;
    }
    for (int u = u0; u < u_end; ++u) {
      const float t = static_cast<float>(u - u0);
      const float r = r0 + t * dr, c = c0 + t * dc;
      if (all_inside || (r >= in_lo && r <= in_row_hi && c >= in_lo && c <= in_col_hi)) {
        emit(u, r, c, true);
      } else if (r < out_lo || r > out_row_hi || c < out_lo || c > out_col_hi) {
        emit(u, r, c, false);
      } else {
        emit_exact(u);  // near the border: decide as MapRowSegment does
      }
    }
  };
  for (int j = 0; j + 1 < num_knots; ++j) {
    const int u0 = knot_u[j], u1 = knot_u[j + 1];
    const int u_end = j + 2 == num_knots ? u1 + 1 : u1;  // the last piece includes its end
    const float min_x = std::min(knot_x[j], knot_x[j + 1]);
    if (!keep_outside && min_x < warp.skip_below_x) continue;
    const int h = u1 - u0;
    const float error_px = std::max(knot_curvature[j], knot_curvature[j + 1]) *
                           static_cast<float>(h * h) * 0.125f;
    if (min_x >= kSmoothMinX && error_px <= kMaxInterpolationErrorPx) {
      interpolate(u0, u_end, knot_row[j], knot_col[j], knot_row[j + 1], knot_col[j + 1], h);
    } else if (min_x >= kSmoothMinX && error_px <= 4.0f * kMaxInterpolationErrorPx && h >= 2) {
      // Halving the piece quarters the error: one more exact knot in the middle.
      const int u_mid = u0 + h / 2;
      float r_mid = 0.0f, c_mid = 0.0f, x_mid = 0.0f;
      MapOne(m, kind, ca[u_mid], sa[u_mid], &r_mid, &c_mid, &x_mid);
      interpolate(u0, u_mid, knot_row[j], knot_col[j], r_mid, c_mid, u_mid - u0);
      interpolate(u_mid, u_end, r_mid, c_mid, knot_row[j + 1], knot_col[j + 1], u1 - u_mid);
    } else {
      for (int u = u0; u < u_end; ++u) emit_exact(u);
    }
  }
  samples->count = keep_outside ? n : count;
}

void AccumulateRowSamples(const uint8_t* rgb, int rows, int cols, const RowSamples& samples,
                          bool feather, float* row_accumulator) {
  const float* sample_row = samples.row.data();
  const float* sample_col = samples.col.data();
  const int* sample_index = samples.index.data();
  const int count = samples.count;
#if defined(__SSE2__)
  // Four samples at a time: clamped coordinates, the top-left tap's byte offset, 1/128 px
  // fixed-point bilinear weights (products <= 2^14 fit the 16-bit lanes of _mm_mullo_epi16) and
  // the blend weight. Then per pixel: (left column, right column) x (top, bottom) taps as 16-bit
  // lanes [R_top, R_bottom, G_top, G_bottom, B_top, B_bottom, -, -]; one multiply-add per column
  // with its (top, bottom) weights sums each channel in 32 bits, scaled by 2^14.
  const __m128 zero_ps = _mm_setzero_ps();
  const __m128 max_col = _mm_set1_ps(static_cast<float>(cols - 1));
  const __m128 max_row = _mm_set1_ps(static_cast<float>(rows - 1));
  const __m128 max_x0 = _mm_set1_ps(static_cast<float>(cols - 2));
  const __m128 max_y0 = _mm_set1_ps(static_cast<float>(rows - 2));
  const __m128 fixed_one = _mm_set1_ps(128.0f);
  const __m128i fixed_one_i = _mm_set1_epi32(128);
  const __m128 cols_ps = _mm_set1_ps(static_cast<float>(cols));
  const __m128 three = _mm_set1_ps(3.0f);
  const __m128 half = _mm_set1_ps(0.5f), one = _mm_set1_ps(1.0f);
  const __m128 two_over_cols = _mm_set1_ps(2.0f / cols), two_over_rows = _mm_set1_ps(2.0f / rows);
  const __m128 min_feather = _mm_set1_ps(1e-3f);
  const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
  const __m128 unit_scale = _mm_set1_ps(1.0f / (1 << 14));
  const __m128i zero = _mm_setzero_si128();
  const __m128i rgb_lanes = _mm_set_epi32(0, -1, -1, -1);
  const __m128i unit_weight = _mm_set_epi32(1 << 14, 0, 0, 0);
  const int64_t stride = static_cast<int64_t>(cols) * 3;
  alignas(16) int32_t offset[4];
  auto load4 = [](const uint8_t* p) {
    int32_t word;
    std::memcpy(&word, p, sizeof(word));
    return _mm_cvtsi32_si128(word);
  };
  for (int base = 0; base < count; base += 4) {
    const __m128 col = _mm_loadu_ps(sample_col + base);  // the arrays are padded by 4
    const __m128 row = _mm_loadu_ps(sample_row + base);
    const __m128 cf = _mm_min_ps(_mm_max_ps(col, zero_ps), max_col);
    const __m128 rf = _mm_min_ps(_mm_max_ps(row, zero_ps), max_row);
    const __m128 x0 = _mm_cvtepi32_ps(_mm_cvttps_epi32(_mm_min_ps(cf, max_x0)));
    const __m128 y0 = _mm_cvtepi32_ps(_mm_cvttps_epi32(_mm_min_ps(rf, max_y0)));
    const __m128i fx = _mm_cvtps_epi32(_mm_mul_ps(_mm_sub_ps(cf, x0), fixed_one));  // [0, 128]
    const __m128i fy = _mm_cvtps_epi32(_mm_mul_ps(_mm_sub_ps(rf, y0), fixed_one));
    const __m128i gx = _mm_sub_epi32(fixed_one_i, fx), gy = _mm_sub_epi32(fixed_one_i, fy);
    // Per pixel (w_top | w_bottom << 16) of its left and right columns.
    const __m128i weights_left =
        _mm_or_si128(_mm_mullo_epi16(gx, gy), _mm_slli_epi32(_mm_mullo_epi16(gx, fy), 16));
    const __m128i weights_right =
        _mm_or_si128(_mm_mullo_epi16(fx, gy), _mm_slli_epi32(_mm_mullo_epi16(fx, fy), 16));
    const __m128i offsets =
        _mm_cvttps_epi32(_mm_mul_ps(_mm_add_ps(_mm_mul_ps(y0, cols_ps), x0), three));
    __m128 w = unit_scale;
    if (feather) {  // FeatherWeight, four at a time
      const __m128 tx = _mm_sub_ps(
          one, _mm_and_ps(_mm_sub_ps(_mm_mul_ps(_mm_add_ps(col, half), two_over_cols), one),
                          abs_mask));
      const __m128 ty = _mm_sub_ps(
          one, _mm_and_ps(_mm_sub_ps(_mm_mul_ps(_mm_add_ps(row, half), two_over_rows), one),
                          abs_mask));
      w = _mm_mul_ps(_mm_max_ps(_mm_mul_ps(tx, ty), min_feather), unit_scale);
    }
    _mm_store_si128(reinterpret_cast<__m128i*>(offset), offsets);
    // One pixel: lane K of the group.
    auto add_pixel = [&](auto lane) {
      constexpr int kLane = decltype(lane)::value;
      constexpr int kBroadcast = _MM_SHUFFLE(kLane, kLane, kLane, kLane);
      const uint8_t* p00 = rgb + offset[kLane];
      const uint8_t* p10 = p00 + stride;
      const __m128i left = _mm_unpacklo_epi8(_mm_unpacklo_epi8(load4(p00), load4(p10)), zero);
      const __m128i right =
          _mm_unpacklo_epi8(_mm_unpacklo_epi8(load4(p00 + 3), load4(p10 + 3)), zero);
      const __m128i w_left = _mm_and_si128(_mm_shuffle_epi32(weights_left, kBroadcast), rgb_lanes);
      const __m128i w_right =
          _mm_and_si128(_mm_shuffle_epi32(weights_right, kBroadcast), rgb_lanes);
      const __m128i sum = _mm_or_si128(
          _mm_add_epi32(_mm_madd_epi16(left, w_left), _mm_madd_epi16(right, w_right)),
          unit_weight);
      float* pixel = row_accumulator + static_cast<int64_t>(sample_index[base + kLane]) * 4;
      _mm_storeu_ps(pixel, _mm_add_ps(_mm_loadu_ps(pixel),
                                      _mm_mul_ps(_mm_cvtepi32_ps(sum),
                                                 _mm_shuffle_ps(w, w, kBroadcast))));
    };
    const int lanes = count - base;
    add_pixel(std::integral_constant<int, 0>());
    if (lanes > 1) add_pixel(std::integral_constant<int, 1>());
    if (lanes > 2) add_pixel(std::integral_constant<int, 2>());
    if (lanes > 3) add_pixel(std::integral_constant<int, 3>());
  }
#else
  for (int i = 0; i < count; ++i) {
    const float row = sample_row[i], col = sample_col[i];
    const float cf = std::min(std::max(col, 0.0f), static_cast<float>(cols - 1));
    const float rf = std::min(std::max(row, 0.0f), static_cast<float>(rows - 1));
    const int x0 = static_cast<int>(std::min(cf, static_cast<float>(cols - 2)));
    const int y0 = static_cast<int>(std::min(rf, static_cast<float>(rows - 2)));
    const int fx = static_cast<int>(std::lrint((cf - x0) * 128.0f));  // [0, 128]
    const int fy = static_cast<int>(std::lrint((rf - y0) * 128.0f));
    const int w00 = (128 - fx) * (128 - fy), w01 = fx * (128 - fy);
    const int w10 = (128 - fx) * fy, w11 = fx * fy;
    const uint8_t* p00 = rgb + (static_cast<int64_t>(y0) * cols + x0) * 3;
    const uint8_t* p10 = p00 + static_cast<int64_t>(cols) * 3;
    const float w = feather ? FeatherWeight(rows, cols, row, col) : 1.0f;
    float* pixel = row_accumulator + static_cast<int64_t>(sample_index[i]) * 4;
    const float scale = w * (1.0f / (1 << 14));
    for (int ch = 0; ch < 3; ++ch) {
      pixel[ch] += scale * static_cast<float>(w00 * p00[ch] + w01 * p00[ch + 3] +
                                              w10 * p10[ch] + w11 * p10[ch + 3]);
    }
    pixel[3] += w;
  }
#endif
}

}  // namespace orientrack::stitch::detail
