#include "vision/photometric_alignment.h"

#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/quaternion.h"
#include "core/units.h"

namespace orientrack::vision {
namespace {

using ::testing::HasSubstr;

// A world without corners: random grey levels blurred into soft blobs (an equirectangular
// image, the panorama convention: column (pi - azimuth) / 2pi * W, row (pi/2 - elevation) / pi
// * H).
cv::Mat SoftWorld(double blur_px) {
  cv::Mat noise(512, 1024, CV_32F);
  cv::RNG rng(3);
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::Mat world;
  cv::GaussianBlur(noise, world, cv::Size(0, 0), blur_px, blur_px, cv::BORDER_REFLECT);
  cv::normalize(world, world, 40.0, 215.0, cv::NORM_MINMAX);
  return world;
}

// What the camera sees at R_world_camera, grey levels * gain + offset, 8-bit.
cv::Mat Render(const cv::Mat& world, const camera::CameraModel& model,
               const Eigen::Matrix3d& R_world_camera, double gain = 1.0, double offset = 0.0) {
  cv::Mat map_x(model.rows(), model.cols(), CV_32F), map_y(model.rows(), model.cols(), CV_32F);
  for (int r = 0; r < model.rows(); ++r) {
    for (int c = 0; c < model.cols(); ++c) {
      const Eigen::Vector3d d = R_world_camera * model.PixelToRay(r, c);
      const double azimuth = std::atan2(d.y(), d.x());
      const double elevation = std::asin(std::clamp(d.z(), -1.0, 1.0));
      map_x.at<float>(r, c) =
          static_cast<float>((kPi - azimuth) / (2 * kPi) * world.cols - 0.5);
      map_y.at<float>(r, c) = static_cast<float>((kPi / 2 - elevation) / kPi * world.rows - 0.5);
    }
  }
  cv::Mat seen, frame;
  cv::remap(world, seen, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  seen.convertTo(frame, CV_8U, gain, offset);
  return frame;
}

Eigen::Matrix3d Turn(const Eigen::Vector3d& axis, double angle_deg) {
  return Exp<double>(Eigen::Vector3d(axis.normalized() * angle_deg * kDegToRad))
      .toRotationMatrix();
}

struct Pair {
  camera::CameraModel model{camera::CameraModelOptions()};
  Eigen::Matrix3d R_world_a, R_world_b, R_a_b;
};

Pair MakePair() {
  Pair pair;
  pair.R_world_a = Turn(Eigen::Vector3d(0.2, 0.5, 1.0), 35.0);
  pair.R_world_b = pair.R_world_a * Turn(Eigen::Vector3d(0.3, -0.4, 1.0), 4.0);
  pair.R_a_b = pair.R_world_a.transpose() * pair.R_world_b;
  return pair;
}

double ErrorDeg(const Eigen::Matrix3d& estimate, const Eigen::Matrix3d& truth) {
  return AngleBetween(Eigen::Quaterniond(estimate), Eigen::Quaterniond(truth)) * kRadToDeg;
}

TEST(AlignPhotometrically, FindsTheRotationOfFramesWithoutCornersAcrossAnExposureChange) {
  const Pair pair = MakePair();
  const cv::Mat world = SoftWorld(8.0);
  const PhotometricOptions options;
  const AlignmentPyramid a = MakeAlignmentPyramid(Render(world, pair.model, pair.R_world_a), options);
  const AlignmentPyramid b =
      MakeAlignmentPyramid(Render(world, pair.model, pair.R_world_b, 1.3, -25.0), options);
  EXPECT_EQ(a.scale, 2);  // 320 columns reduced to 160
  ASSERT_EQ(a.image.size(), 3u);
  // The prior 1 deg off.
  const Eigen::Matrix3d prior = pair.R_a_b * Turn(Eigen::Vector3d(1.0, 0.5, -0.3), 1.0);
  const PhotometricPair result = AlignPhotometrically(a, b, pair.model, prior, options);
  ASSERT_TRUE(result.verified) << result.reason;
  EXPECT_LT(ErrorDeg(result.R_a_b, pair.R_a_b), 0.03);
  EXPECT_GT(result.ncc, 0.99);
  EXPECT_GT(result.pixels, options.min_pixels);
  EXPECT_GT(result.sigma_rad, 0.0);
  EXPECT_LT(result.max_sigma_rad, options.max_sigma_deg * kDegToRad);
  EXPECT_NEAR(result.correction_rad * kRadToDeg, 1.0, 0.05);
}

// The frame exposed while the camera turns by `exposure_rotation` (camera frame) about
// R_world_camera at mid-exposure: the mean of 32 views over the exposure.
cv::Mat RenderBlurred(const cv::Mat& world, const camera::CameraModel& model,
                      const Eigen::Matrix3d& R_world_camera,
                      const Eigen::Vector3d& exposure_rotation) {
  constexpr int kViews = 32;
  cv::Mat sum = cv::Mat::zeros(model.rows(), model.cols(), CV_32F);
  for (int i = 0; i < kViews; ++i) {
    const double s = (i + 0.5) / kViews - 0.5;
    const Eigen::Matrix3d R =
        R_world_camera * Exp<double>(Eigen::Vector3d(s * exposure_rotation)).toRotationMatrix();
    cv::Mat view;
    Render(world, model, R).convertTo(view, CV_32F);
    sum += view;
  }
  cv::Mat frame;
  sum.convertTo(frame, CV_8U, 1.0 / kViews);
  return frame;
}

// The exposure path of a camera turning at a constant rate: Exp(s * turn), s evenly spread.
QuaternionVector ConstantRatePath(const Eigen::Vector3d& turn) {
  QuaternionVector path;
  for (int i = 0; i < kExposurePathInstants; ++i) {
    const double s = (i + 0.5) / kExposurePathInstants - 0.5;
    path.push_back(Exp<double>(Eigen::Vector3d(s * turn)));
  }
  return path;
}

TEST(AlignPhotometrically, ModelsTheMotionBlurOfBothFrames) {
  const Pair pair = MakePair();
  const cv::Mat world = SoftWorld(3.0);
  const PhotometricOptions options;
  struct Case {
    double exposure_s, rate_deg_s, max_error_deg;
  };
  for (const Case& c : {Case{0.005, 100.0, 0.005}, Case{0.012, 300.0, 0.005},
                        Case{0.02, 300.0, 0.015}}) {
    SCOPED_TRACE(testing::Message() << c.exposure_s << " s at " << c.rate_deg_s << " deg/s");
    // Frame a turning fast about one axis, frame b at half the rate about another.
    const Eigen::Vector3d blur_a =
        Eigen::Vector3d(0.2, 1.0, 0.1).normalized() * c.rate_deg_s * c.exposure_s * kDegToRad;
    const Eigen::Vector3d blur_b = Eigen::Vector3d(1.0, -0.2, 0.6).normalized() * 0.5 *
                                   c.rate_deg_s * c.exposure_s * kDegToRad;
    AlignmentPyramid a =
        MakeAlignmentPyramid(RenderBlurred(world, pair.model, pair.R_world_a, blur_a), options);
    AlignmentPyramid b =
        MakeAlignmentPyramid(RenderBlurred(world, pair.model, pair.R_world_b, blur_b), options);
    const Eigen::Matrix3d prior = pair.R_a_b * Turn(Eigen::Vector3d(1.0, 0.5, -0.3), 0.5);
    const PhotometricPair plain = AlignPhotometrically(a, b, pair.model, prior, options);
    a.exposure_path = ConstantRatePath(blur_a);
    b.exposure_path = ConstantRatePath(blur_b);
    const PhotometricPair modelled = AlignPhotometrically(a, b, pair.model, prior, options);
    ASSERT_TRUE(modelled.verified) << modelled.reason;
    EXPECT_LT(ErrorDeg(modelled.R_a_b, pair.R_a_b), c.max_error_deg);
    EXPECT_GT(modelled.ncc, 0.999);
    EXPECT_LE(ErrorDeg(modelled.R_a_b, pair.R_a_b), ErrorDeg(plain.R_a_b, pair.R_a_b) + 1e-3);
    if (c.exposure_s == 0.02) {
      // 6 deg of blur against 3 about another axis: unmodelled, the frames no longer match
      // (their correlation under 0.9) and the rotation is several times further off.
      EXPECT_FALSE(plain.verified);
      EXPECT_GT(ErrorDeg(plain.R_a_b, pair.R_a_b), 4.0 * ErrorDeg(modelled.R_a_b, pair.R_a_b));
    }
  }
}

TEST(ExposurePath, FollowsTheTrajectoryAroundTheCapture) {
  // A body turning at 2 rad/s about z, the camera turned against it: the path is the camera's
  // turn over the exposure, constant rate about the camera's image of the body's z axis.
  Trajectory body;
  const Eigen::Vector3d rate(0.0, 0.0, 2.0);
  for (int i = 0; i <= 100; ++i) {
    body.timestamp_s.push_back(0.01 * i);
    body.q_world_body.push_back(Exp<double>(Eigen::Vector3d(0.01 * i * rate)));
  }
  const Eigen::Quaterniond q_body_camera = Exp<double>(Eigen::Vector3d(0.3, -0.2, 0.1));
  const QuaternionVector path = ExposurePath(body, 0.5, 0.02, q_body_camera);
  ASSERT_EQ(path.size(), static_cast<size_t>(kExposurePathInstants));
  const QuaternionVector expected =
      ConstantRatePath(q_body_camera.conjugate() * (0.02 * rate));
  for (int i = 0; i < kExposurePathInstants; ++i) {
    EXPECT_LT(AngleBetween(path[i], expected[i]), 1e-9) << i;
  }
  EXPECT_TRUE(ExposurePath(body, 0.5, 0.0, q_body_camera).empty());
}

TEST(AlignPhotometrically, RejectsFlatFramesAndFalseMinima) {
  const Pair pair = MakePair();
  const PhotometricOptions options;
  const cv::Mat flat(pair.model.rows(), pair.model.cols(), CV_8UC1, cv::Scalar(128));
  const AlignmentPyramid flat_pyramid = MakeAlignmentPyramid(flat, options);
  PhotometricPair result =
      AlignPhotometrically(flat_pyramid, flat_pyramid, pair.model, pair.R_a_b, options);
  EXPECT_FALSE(result.verified);
  EXPECT_THAT(result.reason, HasSubstr("too few textured pixels"));

  // Two unrelated views: no rotation explains one by the other.
  const cv::Mat world = SoftWorld(8.0);
  const AlignmentPyramid a = MakeAlignmentPyramid(Render(world, pair.model, pair.R_world_a), options);
  const AlignmentPyramid elsewhere = MakeAlignmentPyramid(
      Render(world, pair.model, Turn(Eigen::Vector3d::UnitZ(), 150.0) * pair.R_world_a), options);
  result = AlignPhotometrically(a, elsewhere, pair.model, Eigen::Matrix3d::Identity(), options);
  EXPECT_FALSE(result.verified);

  // Different pyramids.
  PhotometricOptions other = options;
  other.max_cols = 80;
  const AlignmentPyramid smaller = MakeAlignmentPyramid(flat, other);
  result = AlignPhotometrically(flat_pyramid, smaller, pair.model, pair.R_a_b, options);
  EXPECT_FALSE(result.verified);
  EXPECT_EQ(result.reason, "no pyramid");
}

TEST(PhotometricOptions, IsValidNamesTheField) {
  std::string error;
  EXPECT_TRUE(PhotometricOptions().IsValid(&error));
  PhotometricOptions options;
  options.levels = 0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "PhotometricOptions::levels = 0: must be in [1, 8]");
  options = PhotometricOptions();
  options.min_ncc = 1.5;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "PhotometricOptions::min_ncc = 1.5: must be in [0, 1]");
  options = PhotometricOptions();
  options.max_correction_deg = 0.0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("max_correction_deg = 0"));
}

}  // namespace
}  // namespace orientrack::vision
