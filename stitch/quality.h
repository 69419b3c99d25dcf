// How close a stitched panorama is to the world it was rendered from.
#ifndef ORIENTRACK_STITCH_QUALITY_H_
#define ORIENTRACK_STITCH_QUALITY_H_

#include <cstdint>
#include <string>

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

// The world photograph (equirectangular CV_8UC3) resampled into the panorama's geometry:
// area-averaged to the panorama's width, then (cylindrical) remapped row by row.
[[nodiscard]] bool MakeReferencePanorama(const cv::Mat& world_rgb, const PanoramaGeometry& geometry,
                                         cv::Mat* reference_rgb, std::string* error);

}  // namespace orientrack::stitch

#endif  // ORIENTRACK_STITCH_QUALITY_H_
