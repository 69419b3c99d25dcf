#include "vision/rotation_ransac.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace orientrack::vision {
namespace {

double RotationAngleRad(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

Eigen::Matrix3d SomeRotation() {
  return (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(-0.1, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// Bearings within a 60 x 45 deg field of view around +x.
Eigen::Vector3d RandomBearing(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> azimuth(-0.52, 0.52), elevation(-0.39, 0.39);
  const double az = azimuth(*rng), el = elevation(*rng);
  return Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
}

// A small random rotation of a unit vector by an angle of standard deviation sigma_rad per axis.
Eigen::Vector3d Perturb(const Eigen::Vector3d& v, double sigma_rad, std::mt19937_64* rng) {
  std::normal_distribution<double> noise(0.0, sigma_rad);
  const Eigen::Vector3d delta(noise(*rng), noise(*rng), noise(*rng));
  return (Eigen::AngleAxisd(delta.norm(), delta.normalized()) * v).normalized();
}

TEST(SolveRotationFromBearings, TwoNoiseFreeBearingsGiveTheExactRotation) {
  const Eigen::Matrix3d R_a_b = SomeRotation();
  const std::vector<Eigen::Vector3d> b = {Eigen::Vector3d(1, 0.2, -0.1).normalized(),
                                          Eigen::Vector3d(1, -0.3, 0.25).normalized()};
  const std::vector<Eigen::Vector3d> a = {R_a_b * b[0], R_a_b * b[1]};
  Eigen::Matrix3d estimate;
  std::string error;
  ASSERT_TRUE(SolveRotationFromBearings(a, b, {}, &estimate, &error)) << error;
  constexpr double kToleranceRad = 1e-12;
  EXPECT_LT(RotationAngleRad(estimate.transpose() * R_a_b), kToleranceRad);
  EXPECT_NEAR(estimate.determinant(), 1.0, 1e-12);
}

TEST(SolveRotationFromBearings, ManyNoisyBearingsGiveTheLeastSquaresRotation) {
  std::mt19937_64 rng(7);
  const Eigen::Matrix3d R_a_b = SomeRotation();
  std::vector<Eigen::Vector3d> a, b;
  for (int k = 0; k < 400; ++k) {
    b.push_back(RandomBearing(&rng));
    a.push_back(Perturb(R_a_b * b.back(), 1e-3, &rng));
  }
  Eigen::Matrix3d estimate;
  std::string error;
  ASSERT_TRUE(SolveRotationFromBearings(a, b, {}, &estimate, &error)) << error;
  // 1 mrad noise per bearing over 400 bearings: the fit is good to well under 0.5 mrad.
  constexpr double kToleranceRad = 5e-4;
  EXPECT_LT(RotationAngleRad(estimate.transpose() * R_a_b), kToleranceRad);
}

TEST(SolveRotationFromBearings, RejectsParallelBearingsAndTooFew) {
  const std::vector<Eigen::Vector3d> b = {Eigen::Vector3d::UnitX(), 2.0 * Eigen::Vector3d::UnitX()};
  Eigen::Matrix3d estimate;
  std::string error;
  EXPECT_FALSE(SolveRotationFromBearings(b, b, {}, &estimate, &error));
  EXPECT_NE(error.find("degenerate"), std::string::npos) << error;
  EXPECT_FALSE(SolveRotationFromBearings({b[0]}, {b[0]}, {}, &estimate, &error));
  EXPECT_NE(error.find("need >= 2"), std::string::npos) << error;
  EXPECT_FALSE(SolveRotationFromBearings(b, {b[0]}, {}, &estimate, &error));
}

TEST(EstimateRotationRansac, RecoversRotationWithNoiseAndHalfOutliers) {
  std::mt19937_64 rng(3);
  const Eigen::Matrix3d R_a_b = SomeRotation();
  std::vector<Eigen::Vector3d> a, b;
  std::vector<bool> is_inlier;
  constexpr double kPixelRad = 0.0032725;  // 60 deg / 320 px
  for (int k = 0; k < 200; ++k) {
    b.push_back(RandomBearing(&rng));
    const bool inlier = k % 2 == 0;
    a.push_back(inlier ? Perturb(R_a_b * b.back(), 0.3 * kPixelRad, &rng)
                       : (R_a_b * RandomBearing(&rng)).eval());
    is_inlier.push_back(inlier);
  }
  RotationRansacOptions options;
  options.threshold_rad = 2.0 * kPixelRad;
  RotationRansacResult result;
  std::string error;
  ASSERT_TRUE(EstimateRotationRansac(a, b, options, &result, &error)) << error;
  constexpr double kToleranceRad = 0.1 * kPixelRad;
  EXPECT_LT(RotationAngleRad(result.R_a_b.transpose() * R_a_b), kToleranceRad);
  int true_inliers = 0;
  for (const int k : result.inliers) true_inliers += is_inlier[k] ? 1 : 0;
  EXPECT_GE(true_inliers, 95);  // of 100
  EXPECT_LE(static_cast<int>(result.inliers.size()) - true_inliers, 3);
  EXPECT_LT(result.rms_error_rad, options.threshold_rad);

  // Deterministic: the same seed gives the same answer.
  RotationRansacResult again;
  ASSERT_TRUE(EstimateRotationRansac(a, b, options, &again, &error)) << error;
  EXPECT_EQ(again.inliers, result.inliers);
  EXPECT_EQ(again.iterations, result.iterations);
  EXPECT_TRUE(again.R_a_b.isApprox(result.R_a_b, 0.0));
}

TEST(EstimateRotationRansac, PureOutliersGiveFewInliers) {
  std::mt19937_64 rng(11);
  std::vector<Eigen::Vector3d> a, b;
  for (int k = 0; k < 100; ++k) {
    a.push_back(RandomBearing(&rng));
    b.push_back(RandomBearing(&rng));
  }
  RotationRansacOptions options;
  RotationRansacResult result;
  std::string error;
  ASSERT_TRUE(EstimateRotationRansac(a, b, options, &result, &error)) << error;
  EXPECT_LT(result.inliers.size(), 10u);
}

TEST(EstimateRotationRansac, RejectsInvalidOptionsNamingTheField) {
  RotationRansacOptions options;
  options.threshold_rad = 0.0;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_EQ(error, "RotationRansacOptions::threshold_rad = 0: must be > 0");
  RotationRansacResult result;
  const std::vector<Eigen::Vector3d> b = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()};
  EXPECT_FALSE(EstimateRotationRansac(b, b, options, &result, &error));
  options = RotationRansacOptions();
  options.min_iterations = 0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("min_iterations"), std::string::npos);
}

}  // namespace
}  // namespace orientrack::vision
