#include "stitch/quality.h"

#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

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

}  // namespace orientrack::stitch
