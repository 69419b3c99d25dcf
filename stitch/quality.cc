#include "stitch/quality.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "camera/fast_math.h"
#include "core/quaternion.h"
#include "core/units.h"

namespace orientrack::stitch {

bool CoveredPsnr(const cv::Mat& panorama_rgba, const cv::Mat& reference_rgb, PsnrResult* result,
                 std::string* error) {
  if (panorama_rgba.type() != CV_8UC4 || reference_rgb.type() != CV_8UC3) {
    *error = "PSNR: expected an 8-bit RGBA panorama and an 8-bit RGB reference";
    return false;
  }
  if (panorama_rgba.size() != reference_rgb.size()) {
    *error = "PSNR: panorama is " + std::to_string(panorama_rgba.cols) + " x " +
             std::to_string(panorama_rgba.rows) + ", reference " +
             std::to_string(reference_rgb.cols) + " x " + std::to_string(reference_rgb.rows);
    return false;
  }
  double sum_squared = 0.0;
  int64_t covered = 0;
  for (int v = 0; v < panorama_rgba.rows; ++v) {
    const cv::Vec4b* pano = panorama_rgba.ptr<cv::Vec4b>(v);
    const cv::Vec3b* reference = reference_rgb.ptr<cv::Vec3b>(v);
    int64_t row_squared = 0;
    for (int u = 0; u < panorama_rgba.cols; ++u) {
      if (pano[u][3] != 255) continue;
      ++covered;
      for (int ch = 0; ch < 3; ++ch) {
        const int d = static_cast<int>(pano[u][ch]) - reference[u][ch];
        row_squared += d * d;
      }
    }
    sum_squared += static_cast<double>(row_squared);
  }
  if (covered == 0) {
    *error = "PSNR: no covered pixels (alpha 255) in the panorama";
    return false;
  }
  result->covered_pixels = covered;
  result->mse = sum_squared / (3.0 * covered);
  result->psnr_db = result->mse > 0.0 ? 10.0 * std::log10(255.0 * 255.0 / result->mse)
                                      : std::numeric_limits<double>::infinity();
  return true;
}

bool MakeReferencePanorama(const cv::Mat& world_rgb, const PanoramaGeometry& geometry,
                           cv::Mat* reference_rgb, std::string* error) {
  try {
    if (world_rgb.empty() || world_rgb.type() != CV_8UC3) {
      *error = "reference: expected a non-empty 8-bit RGB world image";
      return false;
    }
    const int width = geometry.width_px();
    cv::Mat equirectangular;
    const int interpolation = width < world_rgb.cols ? cv::INTER_AREA : cv::INTER_CUBIC;
    cv::resize(world_rgb, equirectangular, cv::Size(width, width / 2), 0, 0, interpolation);
    if (geometry.projection() == PanoramaProjection::kEquirectangular) {
      *reference_rgb = equirectangular;
      return true;
    }
    const int height = geometry.height_px();
    cv::Mat map_x(height, width, CV_32F), map_y(height, width, CV_32F);
    for (int v = 0; v < height; ++v) {
      const double elevation_rad = geometry.ElevationOfRow(v + 0.5);
      const float source_row = static_cast<float>((0.5 * kPi - elevation_rad) / kPi * (width / 2) - 0.5);
      for (int u = 0; u < width; ++u) {
        map_x.at<float>(v, u) = static_cast<float>(u);
        map_y.at<float>(v, u) = source_row;
      }
    }
    cv::remap(equirectangular, *reference_rgb, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REFLECT);
    return true;
  } catch (const cv::Exception& e) {
    *error = std::string("reference: OpenCV error: ") + e.what();
    return false;
  }
}

namespace {

// A covered panorama pixel: its world ray and colour.
struct RaySample {
  float x, y, z;
  float rgb[3];
};

// One level of the alignment search: the panorama's covered pixels on a grid (with the colours
// of the panorama blurred by blur_px, pixels within 3 blur_px of the coverage's edge left out)
// and the equirectangular reference blurred the same.
struct AlignmentLevel {
  std::vector<RaySample> samples;
  cv::Mat reference;  // CV_32FC3, equirectangular, the panorama's width
};

// The level at 1/shrink of the panorama's resolution (shrink 1, 2 or 4; the width stays even),
// blurred by blur_px (full-resolution pixels), samples every `stride` pixels of that level.
AlignmentLevel MakeLevel(const cv::Mat& panorama_rgba, const cv::Mat& reference_rgb,
                         const PanoramaGeometry& geometry, int shrink, double blur_px,
                         int stride) {
  AlignmentLevel level;
  const int width = geometry.width_px() / shrink;
  const PanoramaGeometry small(geometry.projection(), width, geometry.max_elevation_rad());
  cv::Mat rgb, alpha;
  cv::cvtColor(panorama_rgba, rgb, cv::COLOR_RGBA2RGB);
  cv::extractChannel(panorama_rgba, alpha, 3);
  cv::Mat covered = alpha == 255;
  cv::Mat reference = reference_rgb;
  if (shrink > 1) {
    cv::resize(rgb, rgb, cv::Size(width, small.height_px()), 0, 0, cv::INTER_AREA);
    cv::resize(covered, covered, cv::Size(width, small.height_px()), 0, 0, cv::INTER_AREA);
    covered = covered == 255;  // only pixels covered all over
    cv::resize(reference_rgb, reference, cv::Size(width, width / 2), 0, 0, cv::INTER_AREA);
  }
  rgb.convertTo(rgb, CV_32FC3);
  reference.convertTo(level.reference, CV_32FC3);
  const double blur = blur_px / shrink;
  if (blur > 0.0) {
    cv::GaussianBlur(rgb, rgb, cv::Size(), blur);
    cv::GaussianBlur(level.reference, level.reference, cv::Size(), blur, blur,
                     cv::BORDER_REPLICATE);
    const int radius = static_cast<int>(std::ceil(3.0 * blur));
    cv::erode(covered, covered,
              cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 1, 2 * radius + 1)));
  }
  level.samples.reserve(static_cast<size_t>(cv::countNonZero(covered)) / (stride * stride) + 16);
  for (int v = stride / 2; v < rgb.rows; v += stride) {
    const uint8_t* mask = covered.ptr<uint8_t>(v);
    const cv::Vec3f* colour = rgb.ptr<cv::Vec3f>(v);
    const float ce = small.cos_elevation()[v], se = small.sin_elevation()[v];
    for (int u = stride / 2; u < rgb.cols; u += stride) {
      if (!mask[u]) continue;
      // The pixel centre's ray from the geometry's tables.
      level.samples.push_back({ce * small.cos_azimuth()[u], ce * small.sin_azimuth()[u], se,
                               {colour[u][0], colour[u][1], colour[u][2]}});
    }
  }
  return level;
}

// Mean squared error of the samples against the reference at the rotated rays R d.
double RotatedMse(const AlignmentLevel& level, const Eigen::Matrix3d& R) {
  const cv::Mat& reference = level.reference;
  const int width = reference.cols, height = reference.rows;
  const float u_scale = width / (2.0f * camera::detail::kPiF), v_scale = height / camera::detail::kPiF;
  const Eigen::Matrix3f Rf = R.cast<float>();
  double sum = 0.0;
  for (const RaySample& s : level.samples) {
    const float x = Rf(0, 0) * s.x + Rf(0, 1) * s.y + Rf(0, 2) * s.z;
    const float y = Rf(1, 0) * s.x + Rf(1, 1) * s.y + Rf(1, 2) * s.z;
    const float z = Rf(2, 0) * s.x + Rf(2, 1) * s.y + Rf(2, 2) * s.z;
    const float azimuth = camera::detail::FastAtan2(y, x);
    const float elevation = camera::detail::FastAtan2(z, std::sqrt(x * x + y * y));
    // Pixel-centre coordinates of the equirectangular reference (ColumnOfAzimuth - 0.5).
    const float fu = (camera::detail::kPiF - azimuth) * u_scale - 0.5f;
    const float fv = std::clamp((0.5f * camera::detail::kPiF - elevation) * v_scale - 0.5f, 0.0f,
                                static_cast<float>(height - 1));
    const float u_floor = std::floor(fu), v_floor = std::floor(fv);
    const float a = fu - u_floor, b = fv - v_floor;
    int u0 = static_cast<int>(u_floor);  // in [-1, width]: azimuth in [-pi, pi]
    if (u0 < 0) u0 += width;
    if (u0 >= width) u0 -= width;
    const int u1 = u0 + 1 == width ? 0 : u0 + 1;
    const int v0 = static_cast<int>(v_floor), v1 = std::min(v0 + 1, height - 1);
    const cv::Vec3f* row0 = reference.ptr<cv::Vec3f>(v0);
    const cv::Vec3f* row1 = reference.ptr<cv::Vec3f>(v1);
    float sample_sum = 0.0f;
    for (int ch = 0; ch < 3; ++ch) {
      const float value = (1 - b) * ((1 - a) * row0[u0][ch] + a * row0[u1][ch]) +
                          b * ((1 - a) * row1[u0][ch] + a * row1[u1][ch]);
      const float d = s.rgb[ch] - value;
      sample_sum += d * d;
    }
    sum += sample_sum;
  }
  return level.samples.empty() ? std::numeric_limits<double>::infinity()
                               : sum / (3.0 * static_cast<double>(level.samples.size()));
}

}  // namespace

bool AlignedCoveredPsnr(const cv::Mat& panorama_rgba, const cv::Mat& world_rgb,
                        const PanoramaGeometry& geometry, AlignedPsnrResult* result,
                        std::string* error) {
  *result = AlignedPsnrResult();
  const auto start = std::chrono::steady_clock::now();
  if (panorama_rgba.type() != CV_8UC4 || panorama_rgba.cols != geometry.width_px() ||
      panorama_rgba.rows != geometry.height_px()) {
    *error = "aligned PSNR: expected an 8-bit RGBA panorama of the stitcher's geometry";
    return false;
  }
  try {
    // The reference on the sphere: the photograph itself (area-reduced to at most twice the
    // panorama's width), sampled bilinearly at the rotated rays. Not the panorama-sized
    // reference of CoveredPsnr: sampled at its pixel centres without a rotation, that one would
    // be sharper than at any rotation, and the search would find interpolation blur instead of
    // alignment (a VICON panorama gained 1.3 dB from a 0.03 deg turn that way).
    if (world_rgb.empty() || world_rgb.type() != CV_8UC3) {
      *error = "reference: expected a non-empty 8-bit RGB world image";
      return false;
    }
    cv::Mat reference = world_rgb;
    if (world_rgb.cols > 2 * geometry.width_px()) {
      cv::resize(world_rgb, reference,
                 cv::Size(2 * geometry.width_px(), geometry.width_px()), 0, 0, cv::INTER_AREA);
    }
    // Coarse to fine: (blur [px of the panorama], sample stride [px], search steps [deg]). At
    // W = 1920 a pixel is 0.19 deg.
    const double pixel_deg = 360.0 / geometry.width_px();
    struct Stage {
      int shrink;
      double blur_deg;
      int stride;
      std::vector<double> steps_deg;
    };
    const bool can_shrink = geometry.width_px() % 8 == 0 && geometry.width_px() >= 256;
    const Stage stages[] = {{can_shrink ? 4 : 1, 1.0, can_shrink ? 2 : 8, {4.0, 2.0, 1.0, 0.5}},
                            {can_shrink ? 2 : 1, 0.35, can_shrink ? 3 : 6, {0.25, 0.12, 0.06}},
                            {1, 0.0, 4, {0.03, 0.015}}};
    // Every covered pixel at full resolution: the last stage searches on a sixteenth of them, the
    // PSNR is of all.
    const AlignmentLevel all = MakeLevel(panorama_rgba, reference, geometry, 1, 0.0, 1);
    if (all.samples.empty()) {
      *error = "PSNR: no covered pixels (alpha 255) in the panorama";
      return false;
    }
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    constexpr int kMaxMovesPerStep = 40;
    for (const Stage& stage : stages) {
      AlignmentLevel level;
      if (stage.shrink == 1 && stage.blur_deg == 0.0) {
        level.reference = all.reference;  // shared, not copied
        for (size_t i = 0; i < all.samples.size(); i += stage.stride * stage.stride) {
          level.samples.push_back(all.samples[i]);
        }
      } else {
        level = MakeLevel(panorama_rgba, reference, geometry, stage.shrink,
                          stage.blur_deg / pixel_deg, stage.stride);
      }
      if (level.samples.empty()) continue;
      double best = RotatedMse(level, R);
      ++result->evaluations;
      for (const double step_deg : stage.steps_deg) {
        for (int move = 0; move < kMaxMovesPerStep; ++move) {
          Eigen::Matrix3d best_candidate = R;
          for (int axis = 0; axis < 3; ++axis) {
            for (const double sign : {-1.0, 1.0}) {
              const Eigen::Matrix3d candidate =
                  Eigen::AngleAxisd(sign * step_deg * kDegToRad, Eigen::Vector3d::Unit(axis))
                      .toRotationMatrix() *
                  R;
              const double mse = RotatedMse(level, candidate);
              ++result->evaluations;
              if (mse < best) {
                best = mse;
                best_candidate = candidate;
              }
            }
          }
          if (best_candidate == R) break;
          R = best_candidate;
        }
      }
    }
    // All covered pixels, unaligned and at the rotation found, sampled the same way: their
    // ratio is what the alignment gains, applied to CoveredPsnr's unaligned figure.
    const double mse_unaligned = RotatedMse(all, Eigen::Matrix3d::Identity());
    const double mse_aligned = RotatedMse(all, R);
    PsnrResult unaligned;
    cv::Mat reference_in_geometry;
    if (!MakeReferencePanorama(world_rgb, geometry, &reference_in_geometry, error) ||
        !CoveredPsnr(panorama_rgba, reference_in_geometry, &unaligned, error)) {
      return false;
    }
    result->psnr = unaligned;
    if (mse_aligned < mse_unaligned) {
      result->psnr.mse = unaligned.mse * (mse_aligned / mse_unaligned);
      result->psnr.psnr_db = result->psnr.mse > 0.0
                                 ? 10.0 * std::log10(255.0 * 255.0 / result->psnr.mse)
                                 : std::numeric_limits<double>::infinity();
      const Eigen::AngleAxisd rotation(R);
      result->alignment_rotation_deg = kRadToDeg * rotation.angle() * rotation.axis();
    }
    result->time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return true;
  } catch (const cv::Exception& e) {
    *error = std::string("aligned PSNR: OpenCV error: ") + e.what();
    return false;
  }
}

}  // namespace orientrack::stitch
