#include "camera/camera_model.h"
#include "core/units.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "camera/fast_math.h"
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
  const camera::CameraModel camera{camera::CameraModelOptions{}};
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

camera::CameraModelOptions SizedOptions(camera::CameraProjection projection, int rows, int cols,
                                        double hfov_deg) {
  camera::CameraModelOptions options;
  options.projection = projection;
  options.rows = rows;
  options.cols = cols;
  options.hfov_deg = hfov_deg;
  return options;
}

TEST(CameraModel, PixelRayRoundTripBothModels) {
  std::mt19937 rng(3);
  for (const camera::CameraProjection projection :
       {camera::CameraProjection::kEquiangular, camera::CameraProjection::kPinhole}) {
    const camera::CameraModel camera(SizedOptions(projection, 100, 150, 80.0));
    std::uniform_real_distribution<double> row_dist(-0.5, 99.5), col_dist(-0.5, 149.5);
    for (int i = 0; i < 1000; ++i) {
      const double row = row_dist(rng), col = col_dist(rng);
      const Eigen::Vector3d ray = camera.PixelToRay(row, col);
      EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
      double row_back = 0, col_back = 0;
      ASSERT_TRUE(camera.RayToPixel(3.0 * ray, &row_back, &col_back))
          << camera::CameraProjectionName(projection) << " " << row << " " << col;
      EXPECT_NEAR(row_back, row, kTolerancePx);
      EXPECT_NEAR(col_back, col, kTolerancePx);
    }
  }
}

// The projection's Jacobian against central differences of ProjectRay: analytic (equiangular)
// to 1e-6 px per unit ray, forward differences (pinhole, distorted) to 1e-3; rays of any length.
TEST(CameraModel, ProjectRayJacobianMatchesCentralDifferences) {
  std::mt19937 rng(5);
  for (const camera::CameraProjection projection :
       {camera::CameraProjection::kEquiangular, camera::CameraProjection::kPinhole}) {
    camera::CameraModelOptions options = SizedOptions(projection, 120, 160, 70.0);
    if (projection == camera::CameraProjection::kPinhole) {
      options.distortion = camera::LensDistortion::kRadialTangential;
      options.distortion_coefficients = {-0.2, 0.05, 0.0, 0.0, 0.0};
    }
    const camera::CameraModel camera(options);
    const double tolerance = projection == camera::CameraProjection::kPinhole ? 1e-3 : 1e-6;
    std::uniform_real_distribution<double> row_dist(0.0, 119.0), col_dist(0.0, 159.0);
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d ray =
          (1.0 + 0.5 * i / 200.0) * camera.PixelToRay(row_dist(rng), col_dist(rng));
      double row = 0, col = 0, row_only = 0, col_only = 0;
      Eigen::Matrix<double, 2, 3> jacobian;
      ASSERT_TRUE(camera.ProjectRayWithJacobian(ray, &row, &col, &jacobian));
      ASSERT_TRUE(camera.ProjectRay(ray, &row_only, &col_only));
      EXPECT_EQ(row, row_only);
      EXPECT_EQ(col, col_only);
      constexpr double kStep = 1e-5;
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d plus = ray, minus = ray;
        plus[k] += kStep;
        minus[k] -= kStep;
        double rp = 0, cp = 0, rm = 0, cm = 0;
        ASSERT_TRUE(camera.ProjectRay(plus, &rp, &cp) && camera.ProjectRay(minus, &rm, &cm));
        const double scale_row = tolerance * (1 + std::abs(jacobian(0, k)));
        const double scale_col = tolerance * (1 + std::abs(jacobian(1, k)));
        EXPECT_NEAR(jacobian(0, k), (rp - rm) / (2 * kStep), scale_row)
            << camera::CameraProjectionName(projection) << " ray " << i << " axis " << k;
        EXPECT_NEAR(jacobian(1, k), (cp - cm) / (2 * kStep), scale_col)
            << camera::CameraProjectionName(projection) << " ray " << i << " axis " << k;
      }
    }
  }
  // The equiangular model's poles have no azimuth, so no Jacobian.
  const camera::CameraModel equiangular{camera::CameraModelOptions()};
  double row = 0, col = 0;
  Eigen::Matrix<double, 2, 3> jacobian;
  EXPECT_FALSE(
      equiangular.ProjectRayWithJacobian(Eigen::Vector3d::UnitZ(), &row, &col, &jacobian));
}

TEST(CameraModel, RaysOutsideTheFieldOfViewMissTheImage) {
  const camera::CameraModel camera{camera::CameraModelOptions{}};
  double row = 0, col = 0;
  EXPECT_FALSE(camera.RayToPixel(RayOf(31 * kDeg, 0), &row, &col));
  EXPECT_FALSE(camera.RayToPixel(RayOf(0, -23 * kDeg), &row, &col));
  EXPECT_FALSE(camera.RayToPixel(-Eigen::Vector3d::UnitX(), &row, &col));
  EXPECT_TRUE(camera.RayToPixel(RayOf(29 * kDeg, 22 * kDeg), &row, &col));
}

TEST(CameraModel, PinholeDefaultFocalLengthGivesTheHorizontalFieldOfView) {
  camera::CameraModelOptions options;
  options.projection = camera::CameraProjection::kPinhole;
  const camera::CameraModel camera(options);
  EXPECT_NEAR(camera.focal_length_px(), 160.0 / std::tan(30 * kDeg), 1e-9);
  EXPECT_NEAR(camera.hfov_rad(), 60 * kDeg, 1e-12);
  const Eigen::Vector3d edge = camera.PixelToRay(119.5, -0.5);
  EXPECT_NEAR(std::atan2(edge.y(), edge.x()), 30 * kDeg, 1e-12);
}

TEST(CameraModelOptions, RejectsBadFieldsNamingThem) {
  std::string error;
  camera::CameraModelOptions options;
  EXPECT_TRUE(options.IsValid(&error));
  options.hfov_deg = 200;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "CameraModelOptions::hfov_deg = 200: must be in (0, 180)");
  options = camera::CameraModelOptions();
  options.rows = 0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("rows"), std::string::npos);
  camera::CameraProjection projection;
  EXPECT_TRUE(camera::ParseCameraProjection("pinhole", &projection));
  EXPECT_EQ(projection, camera::CameraProjection::kPinhole);
  EXPECT_FALSE(camera::ParseCameraProjection("fisheye", &projection));
}

// EuRoC's cam0 (../shared/data/euroc_micro/mav0/cam0/sensor.yaml): 752 x 480, radial-tangential.
camera::CameraModelOptions EurocCamera() {
  camera::CameraModelOptions options;
  options.projection = camera::CameraProjection::kPinhole;
  options.rows = 480;
  options.cols = 752;
  options.fx_px = 458.654;
  options.fy_px = 457.296;
  options.cx_px = 367.215;
  options.cy_px = 248.375;
  options.distortion = camera::LensDistortion::kRadialTangential;
  options.distortion_coefficients = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05, 0.0};
  return options;
}

// A fisheye lens (Kalibr's equidistant model, TUM-VI-like coefficients), 512 x 512.
camera::CameraModelOptions FisheyeCamera() {
  camera::CameraModelOptions options;
  options.projection = camera::CameraProjection::kPinhole;
  options.rows = 512;
  options.cols = 512;
  options.fx_px = 190.978;
  options.fy_px = 190.973;
  options.cx_px = 254.932;
  options.cy_px = 256.897;
  options.distortion = camera::LensDistortion::kEquidistant;
  options.distortion_coefficients = {0.0034823894, 0.00071520687, -0.0020532361, 0.00020293673, 0};
  return options;
}

cv::Mat CameraMatrix(const camera::CameraModel& camera) {
  return (cv::Mat_<double>(3, 3) << camera.fx_px(), 0, camera.cx_px(), 0, camera.fy_px(),
          camera.cy_px(), 0, 0, 1);
}

// Random rays in OpenCV's axes that land inside the image (by our model), as cv points, and ours.
void RandomRaysInside(const camera::CameraModel& camera, int count, std::vector<cv::Point3d>* cv_points,
                      std::vector<Eigen::Vector3d>* rays) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> row_dist(-0.5, camera.rows() - 0.5);
  std::uniform_real_distribution<double> col_dist(-0.5, camera.cols() - 0.5);
  std::uniform_real_distribution<double> depth(0.5, 20.0);
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d ray = depth(rng) * camera.PixelToRay(row_dist(rng), col_dist(rng));
    rays->push_back(ray);
    cv_points->emplace_back(-ray.y(), -ray.z(), ray.x());  // ours (x fwd, y left, z up) -> OpenCV
  }
}

TEST(CameraModel, RadialTangentialProjectionMatchesOpenCv) {
  const camera::CameraModel camera(EurocCamera());
  std::vector<cv::Point3d> cv_points;
  std::vector<Eigen::Vector3d> rays;
  RandomRaysInside(camera, 2000, &cv_points, &rays);
  const auto& k = camera.options().distortion_coefficients;
  const cv::Mat distortion = (cv::Mat_<double>(1, 5) << k[0], k[1], k[2], k[3], k[4]);
  std::vector<cv::Point2d> projected;
  cv::projectPoints(cv_points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CameraMatrix(camera),
                    distortion, projected);
  double worst_px = 0.0;
  for (size_t i = 0; i < rays.size(); ++i) {
    double row = 0, col = 0;
    ASSERT_TRUE(camera.RayToPixel(rays[i], &row, &col)) << i;
    worst_px = std::max(worst_px, std::hypot(col - projected[i].x, row - projected[i].y));
  }
  EXPECT_LT(worst_px, 1e-8);
  // Unprojection against OpenCV's iterative undistortion, run to convergence.
  std::vector<cv::Point2d> undistorted;
  cv::undistortPoints(projected, undistorted, CameraMatrix(camera), distortion, cv::noArray(),
                      cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-15));
  double worst_rad = 0.0, worst_open_cv_rad = 0.0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const Eigen::Vector3d ray = camera.PixelToRay(projected[i].y, projected[i].x);
    // Chord length = angle for small angles.
    worst_rad = std::max(worst_rad, (ray - rays[i].normalized()).norm());
    const Eigen::Vector3d from_open_cv =
        Eigen::Vector3d(1.0, -undistorted[i].x, -undistorted[i].y).normalized();
    worst_open_cv_rad = std::max(worst_open_cv_rad, (from_open_cv - rays[i].normalized()).norm());
  }
  EXPECT_LT(worst_rad, 1e-11);  // exact inverse
  EXPECT_LT(worst_open_cv_rad, 1e-6);
}

TEST(CameraModel, EquidistantProjectionMatchesOpenCvFisheye) {
  const camera::CameraModel camera(FisheyeCamera());
  EXPECT_GT(camera.MaxImageAngleRad(), 85 * kDeg);  // a fisheye: corners near 90 deg off axis
  std::vector<cv::Point3d> cv_points;
  std::vector<Eigen::Vector3d> rays;
  RandomRaysInside(camera, 2000, &cv_points, &rays);
  // cv::fisheye takes points in front of the camera only.
  std::vector<cv::Point3d> in_front;
  std::vector<Eigen::Vector3d> rays_in_front;
  for (size_t i = 0; i < rays.size(); ++i) {
    if (rays[i].x() > 1e-3 * rays[i].norm()) {
      in_front.push_back(cv_points[i]);
      rays_in_front.push_back(rays[i]);
    }
  }
  ASSERT_GT(in_front.size(), 1800u);
  const auto& k = camera.options().distortion_coefficients;
  const cv::Mat distortion = (cv::Mat_<double>(1, 4) << k[0], k[1], k[2], k[3]);
  std::vector<cv::Point2d> projected;
  cv::fisheye::projectPoints(in_front, projected, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0),
                             CameraMatrix(camera), distortion);
  double worst_px = 0.0;
  for (size_t i = 0; i < in_front.size(); ++i) {
    double row = 0, col = 0;
    ASSERT_TRUE(camera.RayToPixel(rays_in_front[i], &row, &col)) << i;
    worst_px = std::max(worst_px, std::hypot(col - projected[i].x, row - projected[i].y));
  }
  EXPECT_LT(worst_px, 1e-7);
  double worst_rad = 0.0;
  for (size_t i = 0; i < in_front.size(); ++i) {
    const Eigen::Vector3d ray = camera.PixelToRay(projected[i].y, projected[i].x);
    worst_rad = std::max(worst_rad, (ray - rays_in_front[i].normalized()).norm());
  }
  EXPECT_LT(worst_rad, 1e-10);
}

TEST(CameraModel, DistortedRoundTripAndFieldLimits) {
  for (const camera::CameraModelOptions& options : {EurocCamera(), FisheyeCamera()}) {
    const camera::CameraModel camera(options);
    EXPECT_FALSE(camera.IsCentredUndistorted());
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> row_dist(-0.5, options.rows - 0.5);
    std::uniform_real_distribution<double> col_dist(-0.5, options.cols - 0.5);
    for (int i = 0; i < 2000; ++i) {
      const double row = row_dist(rng), col = col_dist(rng);
      double row_back = 0, col_back = 0;
      ASSERT_TRUE(camera.RayToPixel(camera.PixelToRay(row, col), &row_back, &col_back));
      EXPECT_NEAR(row_back, row, 1e-8);
      EXPECT_NEAR(col_back, col, 1e-8);
    }
    // Rays beyond the lens's field (where the polynomial would fold back into the image) miss.
    double row = 0, col = 0;
    const double beyond = camera.MaxRayAngleRad() + 0.02;
    EXPECT_FALSE(camera.RayToPixel(
        Eigen::Vector3d(std::cos(beyond), std::sin(beyond), 0.0), &row, &col));
    EXPECT_FALSE(camera.RayToPixel(-Eigen::Vector3d::UnitX(), &row, &col));
  }
  // EuRoC's lens: the corners lie ~50 deg off axis; the fields of view cover the principal point
  // off centre.
  const camera::CameraModel euroc(EurocCamera());
  EXPECT_NEAR(euroc.PixelAngleRad(), 1.0 / 458.654, 1e-12);
  EXPECT_GT(euroc.hfov_rad(), 2.0 * std::atan(376.0 / 458.654));  // barrel distortion widens it
  double row = 0, col = 0;
  ASSERT_TRUE(euroc.RayToPixel(Eigen::Vector3d::UnitX(), &row, &col));
  EXPECT_NEAR(col, 367.215, 1e-12);  // the optical axis lands on the principal point
  EXPECT_NEAR(row, 248.375, 1e-12);
}

TEST(CameraModelOptions, RejectsDistortionsThatFoldInsideTheImage) {
  std::string error;
  camera::CameraModelOptions options = EurocCamera();
  EXPECT_TRUE(options.IsValid(&error)) << error;
  options.distortion_coefficients = {-0.9, 0.0, 0.0, 0.0, 0.0};  // r (1 - 0.9 r^2) peaks at r=0.61
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("folds back"), std::string::npos) << error;
  options = EurocCamera();
  options.cx_px = 800;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "CameraModelOptions::cx_px = 800: must lie inside the image, [-0.5, cols - 0.5]");
  options = EurocCamera();
  options.distortion = camera::LensDistortion::kEquidistant;
  options.distortion_coefficients[4] = 0.1;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("takes 4 coefficients"), std::string::npos) << error;
  options = EurocCamera();
  options.projection = camera::CameraProjection::kEquiangular;
  EXPECT_FALSE(options.IsValid(&error));
  camera::LensDistortion distortion;
  EXPECT_TRUE(camera::ParseLensDistortion("radtan", &distortion));
  EXPECT_EQ(distortion, camera::LensDistortion::kRadialTangential);
  EXPECT_TRUE(camera::ParseLensDistortion("equidistant", &distortion));
  EXPECT_EQ(distortion, camera::LensDistortion::kEquidistant);
  EXPECT_FALSE(camera::ParseLensDistortion("kannala", &distortion));
}

TEST(FastAtan2, MatchesLibraryWithinAMicroradian) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> dist(-3.0f, 3.0f);
  double max_error = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const float y = dist(rng), x = dist(rng);
    max_error = std::max(max_error, std::fabs(static_cast<double>(camera::detail::FastAtan2(y, x)) -
                                              std::atan2(static_cast<double>(y), x)));
  }
  EXPECT_LT(max_error, 1e-6);
  EXPECT_NEAR(camera::detail::FastAtan2(0.0f, -1.0f), kPi, 1e-6);
  EXPECT_NEAR(camera::detail::FastAtan2(1.0f, 0.0f), kPi / 2, 1e-6);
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
