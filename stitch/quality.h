// How close a stitched panorama is to the world it was rendered from.
#ifndef ORIENTRACK_STITCH_QUALITY_H_
#define ORIENTRACK_STITCH_QUALITY_H_

#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "stitch/panorama_geometry.h"

namespace orientrack::stitch {

struct PsnrResult {
  double psnr_db = 0.0;        // 10 log10(255^2 / mse); +inf for identical images
  double mse = 0.0;            // mean squared error over covered pixels and R, G, B [levels^2]
  int64_t covered_pixels = 0;  // pixels with alpha 255
};

// PSNR of the covered pixels (alpha 255) of an RGBA CV_8UC4 panorama against an RGB CV_8UC3
// reference of the same size. Fails when the sizes or types differ or nothing is covered.
[[nodiscard]] bool CoveredPsnr(const cv::Mat& panorama_rgba, const cv::Mat& reference_rgb,
                               PsnrResult* result, std::string* error);

// CoveredPsnr after the one constant rotation of the whole panorama that fits the world best:
// what the eye sees (a sharp panorama turned by half a degree scores as badly as a ghosted one
// unaligned; aligned, only the ghosting counts). alignment_rotation_deg is the rotation vector of
// R_world_panorama: the panorama's ray d shows the world's ray R d. Found by a pattern search
// over the rotation (coarse to fine: steps of 4 deg on images blurred by 1 deg, down to 0.015
// deg on the images themselves), on a grid of covered pixels, against the photograph sampled
// bilinearly at the rotated rays. The result is CoveredPsnr's MSE times the ratio of the
// photograph-sampled MSEs of all covered pixels at the rotation and unrotated: the gain of the
// alignment measured with one sampler (a rotation can then not win by the blur of
// interpolation), never below the unaligned PSNR.
struct AlignedPsnrResult {
  PsnrResult psnr;  // at the best rotation
  Eigen::Vector3d alignment_rotation_deg = Eigen::Vector3d::Zero();
  int evaluations = 0;  // rotations tried
  double time_s = 0.0;   // the search and the final PSNR
};
// panorama_rgba: RGBA CV_8UC4 in `geometry`; world_rgb: the equirectangular photograph.
[[nodiscard]] bool AlignedCoveredPsnr(const cv::Mat& panorama_rgba, const cv::Mat& world_rgb,
                                      const PanoramaGeometry& geometry,
                                      AlignedPsnrResult* result, std::string* error);

// The world photograph (equirectangular CV_8UC3) resampled into the panorama's geometry:
// area-averaged to the panorama's width, then (cylindrical) remapped row by row.
[[nodiscard]] bool MakeReferencePanorama(const cv::Mat& world_rgb, const PanoramaGeometry& geometry,
                                         cv::Mat* reference_rgb, std::string* error);

}  // namespace orientrack::stitch

#endif  // ORIENTRACK_STITCH_QUALITY_H_
