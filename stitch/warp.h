// Inverse mapping of one camera frame into the panorama (stitch::detail): for each panorama
// pixel of the frame's footprint, the world ray (per-row/per-column tables) is rotated into the
// camera frame, projected, and the frame is sampled bilinearly. No holes by construction.
#ifndef ORIENTRACK_STITCH_WARP_H_
#define ORIENTRACK_STITCH_WARP_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "camera/camera_model.h"
#include "stitch/panorama_geometry.h"

namespace orientrack::stitch::detail {

// Panorama pixels a frame can touch: rows [row_begin, row_end), columns [col_begin, col_end) in
// unwrapped units (col_begin may be negative or col_end > W at the +-180 deg seam; the span is
// at most W). Conservative: a few pixels of margin beyond the true footprint.
struct Footprint {
  int row_begin = 0, row_end = 0;
  int col_begin = 0, col_end = 0;
  bool empty() const { return row_end <= row_begin || col_end <= col_begin; }
};

Footprint ComputeFootprint(const camera::CameraModel& camera, const PanoramaGeometry& geometry,
                           const Eigen::Matrix3d& R_world_camera);

// Everything one frame's warp needs, in float.
struct FrameWarp {
  float R_camera_world[9];  // row-major
  const uint8_t* rgb = nullptr;  // interleaved RGB, rows x cols
  Footprint footprint;
  // MapRowSegmentFast skips a piece of a row when a knot's camera ray has x below this (it then
  // lies further outside the image's cone of view than the piece is long). -2: never skip.
  float skip_below_x = -2.0f;
};

// The warp of a frame taken at q_world_body (normalised here) with interleaved RGB pixels `rgb`.
FrameWarp MakeFrameWarp(const Eigen::Quaterniond& q_world_body, const uint8_t* rgb,
                        const camera::CameraModel& camera, const PanoramaGeometry& geometry);

// Samples of one panorama row segment: columns [col_begin, col_end) in [0, W).
struct RowSamples {
  std::vector<float> col, row;  // continuous camera pixel coordinates
  std::vector<int> index;       // panorama column of each sample
  std::vector<uint8_t> inside;  // with keep_outside: 1 where the sample lands inside the image
  int count = 0;
  std::vector<float> ray_x;     // scratch: the camera rays' x
  // MapRowSegmentFast's scratch: the knots' panorama columns and exact camera coordinates.
  std::vector<int> knot_u;
  std::vector<float> knot_row, knot_col, knot_x, knot_ca, knot_sa, knot_curvature;
};

// Maps panorama row `v`, columns [col_begin, col_end) (within [0, W)) into the camera; keeps the
// pixels that land inside the image, or with keep_outside all of them, those outside clamped to
// the image border (an edge-extended fill for pyramid blending) and flagged in `inside`.
void MapRowSegment(const camera::CameraModel& camera, const PanoramaGeometry& geometry,
                   const FrameWarp& warp, int v, int col_begin, int col_end,
                   RowSamples* samples, bool keep_outside = false);

// MapRowSegment's contract, faster: the mapping is evaluated exactly (as MapRowSegment does) at
// knots every kKnotSpacingPx panorama columns and linearly interpolated in between wherever the
// knots' second differences put the interpolation error under kMaxInterpolationErrorPx (pieces
// up to 4x over it are halved with one more exact knot) and the camera ray stays well in front of
// the camera; elsewhere every pixel is mapped exactly. The error is an estimate: tests bound the
// actual deviation from MapRowSegment by 0.05 px (measured ~0.01 px at W = 1920). Pieces
// that cannot reach the image are skipped without per-pixel work: those whose knots lie beyond the
// image's cone of view by more than the piece's angular length, and (interpolated pieces) those
// whose knot segment is more than a pixel outside the image. Pixels whose interpolated position
// is within kBorderBandPx of the image border are re-mapped exactly, so inside/outside is decided
// as MapRowSegment decides it.
constexpr int kKnotSpacingPx = 8;
constexpr float kMaxInterpolationErrorPx = 0.01f;
constexpr float kBorderBandPx = 0.05f;
void MapRowSegmentFast(const camera::CameraModel& camera, const PanoramaGeometry& geometry,
                       const FrameWarp& warp, int v, int col_begin, int col_end,
                       RowSamples* samples, bool keep_outside = false);

// For kAverage / kFeather: adds, for each of samples->count samples (inside the image, as
// MapRowSegment(Fast) leaves them), (w r, w g, w b, w) to the 4-float pixel
// row_accumulator[4 * index] with w = 1 (or FeatherWeight with `feather`). Bilinear weights in
// 1/128 px fixed point; `rgb` must be readable one byte past its last pixel.
void AccumulateRowSamples(const uint8_t* rgb, int rows, int cols, const RowSamples& samples,
                          bool feather, float* row_accumulator);

// Calls segment(col_begin, col_end, shift) for the pieces of the footprint's unwrapped column
// range inside [0, W); shift is the unwrapped column minus the panorama column.
template <typename SegmentFn>
void ForEachSegment(const Footprint& footprint, int width_px, SegmentFn segment) {
  for (int shift = -width_px; shift <= width_px; shift += width_px) {
    const int begin = std::max(footprint.col_begin - shift, 0);
    const int end = std::min(footprint.col_end - shift, width_px);
    if (begin < end) segment(begin, end, shift);
  }
}

// Bilinear sample of an interleaved RGB frame at continuous coordinates inside
// [-0.5, rows - 0.5] x [-0.5, cols - 0.5] (clamped to the pixel centres at the border).
inline void SampleBilinear(const uint8_t* rgb, int rows, int cols, float row, float col,
                           float* out) {
  const float cf = std::min(std::max(col, 0.0f), static_cast<float>(cols - 1));
  const float rf = std::min(std::max(row, 0.0f), static_cast<float>(rows - 1));
  const int x0 = std::min(static_cast<int>(cf), cols - 2);
  const int y0 = std::min(static_cast<int>(rf), rows - 2);
  const float fx = cf - x0, fy = rf - y0;
  const uint8_t* p00 = rgb + (static_cast<int64_t>(y0) * cols + x0) * 3;
  const uint8_t* p10 = p00 + static_cast<int64_t>(cols) * 3;
  const float w00 = (1.0f - fx) * (1.0f - fy), w01 = fx * (1.0f - fy);
  const float w10 = (1.0f - fx) * fy, w11 = fx * fy;
  for (int ch = 0; ch < 3; ++ch) {
    out[ch] = w00 * p00[ch] + w01 * p00[ch + 3] + w10 * p10[ch] + w11 * p10[ch + 3];
  }
}

// Feathering weight: a tent falling to zero at the image border, floored so that every pixel
// the frame covers still counts as covered.
inline float FeatherWeight(int rows, int cols, float row, float col) {
  const float tx = 1.0f - std::fabs(2.0f * (col + 0.5f) / cols - 1.0f);
  const float ty = 1.0f - std::fabs(2.0f * (row + 0.5f) / rows - 1.0f);
  return std::max(tx * ty, 1e-3f);
}

}  // namespace orientrack::stitch::detail

#endif  // ORIENTRACK_STITCH_WARP_H_
