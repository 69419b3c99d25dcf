#include "core/units.h"
#include "stitch/camera_model.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "stitch/fast_math.h"
#include "stitch/panorama_geometry.h"

namespace orientrack::stitch {
namespace {

constexpr double kDeg = kPi / 180.0;
constexpr double kToleranceRad = 1e-12;
constexpr double kTolerancePx = 1e-9;

Eigen::Vector3d RayOf(double azimuth_rad, double elevation_rad) {
  return Eigen::Vector3d(std::cos(elevation_rad) * std::cos(azimuth_rad),
                         std::cos(elevation_rad) * std::sin(azimuth_rad), std::sin(elevation_rad));
}

TEST(CameraModel, CourseCameraFormulaAtSpecificPixels) {
  const CameraModel camera{CameraModelOptions{}};
  ASSERT_EQ(camera.rows(), 240);
  ASSERT_EQ(camera.cols(), 320);
  // Pixel (0, 0): azimuth = (160 - 0.5) * 60/320 deg, elevation = (120 - 0.5) * 45/240 deg.
  const Eigen::Vector3d top_left = camera.PixelToRay(0, 0);
  const Eigen::Vector3d expected_top_left = RayOf(159.5 * 60.0 / 320 * kDeg, 119.5 * 45.0 / 240 * kDeg);
  EXPECT_NEAR((top_left - expected_top_left).norm(), 0.0, kToleranceRad);
  EXPECT_GT(top_left.y(), 0.0);  // left of the optical axis
  EXPECT_GT(top_left.z(), 0.0);  // above it
  // Pixel (239, 319): the bottom right, mirrored.
  const Eigen::Vector3d bottom_right = camera.PixelToRay(239, 319);
  EXPECT_NEAR((bottom_right - RayOf(-159.5 * 60.0 / 320 * kDeg, -119.5 * 45.0 / 240 * kDeg)).norm(),
              0.0, kToleranceRad);
  // Pixel (10, 200).
  EXPECT_NEAR((camera.PixelToRay(10, 200) -
               RayOf((160 - 200.5) * 60.0 / 320 * kDeg, (120 - 10.5) * 45.0 / 240 * kDeg))
                  .norm(),
              0.0, kToleranceRad);
  // The image centre (between pixels 119/120 and 159/160) is the optical axis, x.
  EXPECT_NEAR((camera.PixelToRay(119.5, 159.5) - Eigen::Vector3d::UnitX()).norm(), 0.0,
              kToleranceRad);
  // The image's outer edges are +-30 deg and +-22.5 deg.
  EXPECT_NEAR((camera.PixelToRay(119.5, -0.5) - RayOf(30 * kDeg, 0)).norm(), 0.0, kToleranceRad);
  EXPECT_NEAR((camera.PixelToRay(-0.5, 159.5) - RayOf(0, 22.5 * kDeg)).norm(), 0.0,
              kToleranceRad);
}

TEST(CameraModel, PixelRayRoundTripBothModels) {
  std::mt19937 rng(3);
  for (const CameraProjection projection :
       {CameraProjection::kEquiangular, CameraProjection::kPinhole}) {
    CameraModelOptions options;
    options.projection = projection;
    options.rows = 100;
    options.cols = 150;
    options.hfov_deg = 80;
    const CameraModel camera(options);
    std::uniform_real_distribution<double> row_dist(-0.5, 99.5), col_dist(-0.5, 149.5);
    for (int i = 0; i < 1000; ++i) {
      const double row = row_dist(rng), col = col_dist(rng);
      const Eigen::Vector3d ray = camera.PixelToRay(row, col);
      EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
      double row_back = 0, col_back = 0;
      ASSERT_TRUE(camera.RayToPixel(3.0 * ray, &row_back, &col_back))
          << CameraProjectionName(projection) << " " << row << " " << col;
      EXPECT_NEAR(row_back, row, kTolerancePx);
      EXPECT_NEAR(col_back, col, kTolerancePx);
    }
  }
}

TEST(CameraModel, RaysOutsideTheFieldOfViewMissTheImage) {
  const CameraModel camera{CameraModelOptions{}};
  double row = 0, col = 0;
  EXPECT_FALSE(camera.RayToPixel(RayOf(31 * kDeg, 0), &row, &col));
  EXPECT_FALSE(camera.RayToPixel(RayOf(0, -23 * kDeg), &row, &col));
  EXPECT_FALSE(camera.RayToPixel(-Eigen::Vector3d::UnitX(), &row, &col));
  EXPECT_TRUE(camera.RayToPixel(RayOf(29 * kDeg, 22 * kDeg), &row, &col));
}

TEST(CameraModel, PinholeDefaultFocalLengthGivesTheHorizontalFieldOfView) {
  CameraModelOptions options;
  options.projection = CameraProjection::kPinhole;
  const CameraModel camera(options);
  EXPECT_NEAR(camera.focal_length_px(), 160.0 / std::tan(30 * kDeg), 1e-9);
  EXPECT_NEAR(camera.hfov_rad(), 60 * kDeg, 1e-12);
  const Eigen::Vector3d edge = camera.PixelToRay(119.5, -0.5);
  EXPECT_NEAR(std::atan2(edge.y(), edge.x()), 30 * kDeg, 1e-12);
}

TEST(CameraModelOptions, RejectsBadFieldsNamingThem) {
  std::string error;
  CameraModelOptions options;
  EXPECT_TRUE(options.IsValid(&error));
  options.hfov_deg = 200;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "CameraModelOptions::hfov_deg = 200: must be in (0, 180)");
  options = CameraModelOptions();
  options.rows = 0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("rows"), std::string::npos);
  CameraProjection projection;
  EXPECT_TRUE(ParseCameraProjection("pinhole", &projection));
  EXPECT_EQ(projection, CameraProjection::kPinhole);
  EXPECT_FALSE(ParseCameraProjection("fisheye", &projection));
}

TEST(FastAtan2, MatchesLibraryWithinAMicroradian) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> dist(-3.0f, 3.0f);
  double max_error = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const float y = dist(rng), x = dist(rng);
    max_error = std::max(max_error, std::fabs(static_cast<double>(detail::FastAtan2(y, x)) -
                                              std::atan2(static_cast<double>(y), x)));
  }
  EXPECT_LT(max_error, 1e-6);
  EXPECT_NEAR(detail::FastAtan2(0.0f, -1.0f), kPi, 1e-6);
  EXPECT_NEAR(detail::FastAtan2(1.0f, 0.0f), kPi / 2, 1e-6);
}

TEST(PanoramaGeometry, EquirectangularConventionMatchesThePhotographs) {
  const PanoramaGeometry geometry(PanoramaProjection::kEquirectangular, 1920, 0);
  EXPECT_EQ(geometry.height_px(), 960);
  EXPECT_NEAR(geometry.ColumnOfAzimuth(kPi), 0.0, 1e-12);    // azimuth 180 at the left edge
  EXPECT_NEAR(geometry.ColumnOfAzimuth(0.0), 960.0, 1e-12);  // forward (x) in the middle
  EXPECT_NEAR(geometry.ColumnOfAzimuth(kPi / 2), 480.0, 1e-12);  // +y (left) left of centre
  EXPECT_NEAR(geometry.RowOfElevation(kPi / 2), 0.0, 1e-12);     // zenith on top
  EXPECT_NEAR(geometry.RowOfElevation(0.0), 480.0, 1e-12);
  double u = 0, v = 0;
  ASSERT_TRUE(geometry.PixelOfRay(geometry.RayOfPixel(123.25, 456.5), &u, &v));
  EXPECT_NEAR(u, 123.25, 1e-9);
  EXPECT_NEAR(v, 456.5, 1e-9);
}

TEST(PanoramaGeometry, CylindricalRowsFollowTangentOfElevation) {
  const PanoramaGeometry geometry(PanoramaProjection::kCylindrical, 1000, 60 * kDeg);
  EXPECT_EQ(geometry.height_px(), static_cast<int>(std::lround(1000 * std::tan(60 * kDeg) / kPi)));
  const double h = geometry.height_px();
  EXPECT_NEAR(geometry.RowOfElevation(60 * kDeg), 0.0, 1e-9);
  EXPECT_NEAR(geometry.RowOfElevation(0.0), h / 2, 1e-9);
  EXPECT_NEAR(geometry.RowOfElevation(30 * kDeg),
              (std::tan(60 * kDeg) - std::tan(30 * kDeg)) / (2 * std::tan(60 * kDeg)) * h, 1e-9);
  EXPECT_NEAR(geometry.ElevationOfRow(geometry.RowOfElevation(-0.4)), -0.4, 1e-12);
}

}  // namespace
}  // namespace orientrack::stitch
