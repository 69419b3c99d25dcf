// AverageRotations: relative rotations pull priors that are degrees off onto the true
// orientations; a wrong pair does not; bad input is refused.
#include "estimator/rotation_averaging.h"

#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/quaternion.h"

namespace orientrack {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

struct Scene {
  QuaternionVector truth;
  QuaternionVector prior;
  std::vector<RelativeRotation> relative;
};

// 60 frames turning 5 deg per frame about a slowly changing axis; priors off by up to 6 deg;
// pairs between frames up to 3 apart, 1e-4 rad noise.
Scene MakeScene(std::mt19937* rng) {
  std::normal_distribution<double> noise(0.0, 1.0);
  Scene scene;
  Eigen::Quaterniond q = Exp<double>(Eigen::Vector3d(0.1, -0.2, 0.3));
  for (int j = 0; j < 60; ++j) {
    scene.truth.push_back(q);
    const Eigen::Vector3d axis(std::sin(0.1 * j), 0.3, std::cos(0.1 * j));
    q = (q * Exp<double>(5.0 * kDegToRad * axis.normalized())).normalized();
    const Eigen::Vector3d off(noise(*rng), noise(*rng), noise(*rng));
    scene.prior.push_back(scene.truth.back() * Exp<double>(3.0 * kDegToRad * off));
  }
  for (int a = 0; a < 60; ++a) {
    for (int b = a + 1; b < std::min(60, a + 4); ++b) {
      RelativeRotation r;
      r.a = a;
      r.b = b;
      const Eigen::Vector3d n(noise(*rng), noise(*rng), noise(*rng));
      r.q_a_b = scene.truth[a].conjugate() * scene.truth[b] * Exp<double>(1e-4 * n);
      r.sigma_rad = 1e-4;
      scene.relative.push_back(r);
    }
  }
  return scene;
}

// Largest error after removing the best constant rotation (the priors fix the gauge only to
// their mean), and that rotation's angle.
double WorstAfterGauge(const QuaternionVector& estimate, const QuaternionVector& truth) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (size_t j = 0; j < truth.size(); ++j) sum += Log<double>(truth[j] * estimate[j].conjugate());
  const Eigen::Quaterniond gauge = Exp<double>(sum / static_cast<double>(truth.size()));
  double worst = 0.0;
  for (size_t j = 0; j < truth.size(); ++j) {
    worst = std::max(worst, AngleBetween(gauge * estimate[j], truth[j]));
  }
  return worst;
}

TEST(AverageRotations, PullsPriorsDegreesOffOntoThePairs) {
  std::mt19937 rng(4);
  const Scene scene = MakeScene(&rng);
  EXPECT_GT(WorstAfterGauge(scene.prior, scene.truth), 5.0 * kDegToRad);
  QuaternionVector averaged;
  std::string error;
  ASSERT_TRUE(AverageRotations(scene.prior, scene.relative, {}, &averaged, &error)) << error;
  ASSERT_EQ(averaged.size(), scene.truth.size());
  EXPECT_LT(WorstAfterGauge(averaged, scene.truth), 0.05 * kDegToRad);
}

TEST(AverageRotations, AWrongPairDoesNotMoveTheResult) {
  std::mt19937 rng(5);
  Scene scene = MakeScene(&rng);
  QuaternionVector clean;
  std::string error;
  ASSERT_TRUE(AverageRotations(scene.prior, scene.relative, {}, &clean, &error)) << error;
  // Two wrong associations, 20 deg off, with the confidence of a good pair.
  for (const int m : {10, 70}) {
    scene.relative[m].q_a_b =
        scene.relative[m].q_a_b * Exp<double>(Eigen::Vector3d(0.0, 20.0 * kDegToRad, 0.0));
  }
  QuaternionVector with_outliers;
  ASSERT_TRUE(AverageRotations(scene.prior, scene.relative, {}, &with_outliers, &error)) << error;
  EXPECT_LT(WorstAfterGauge(with_outliers, scene.truth), 0.05 * kDegToRad);
  // Without the robust loss the same pairs bend the chain by degrees.
  for (RelativeRotation& r : scene.relative) r.robust = false;
  QuaternionVector squared;
  ASSERT_TRUE(AverageRotations(scene.prior, scene.relative, {}, &squared, &error)) << error;
  EXPECT_GT(WorstAfterGauge(squared, scene.truth), 1.0 * kDegToRad);
}

TEST(AverageRotations, FramesNoMeasurementReachesKeepTheirPriors) {
  std::mt19937 rng(6);
  Scene scene = MakeScene(&rng);
  // Frame 59 is tied to nothing.
  std::vector<RelativeRotation> relative;
  for (const RelativeRotation& r : scene.relative) {
    if (r.b != 59) relative.push_back(r);
  }
  QuaternionVector averaged;
  std::string error;
  ASSERT_TRUE(AverageRotations(scene.prior, relative, {}, &averaged, &error)) << error;
  EXPECT_LT(AngleBetween(averaged[59], scene.prior[59]), 1e-9);
}

// Camera pairs through a rig turned 3 deg against the bodies, gyro turns between the bodies: the
// rig is found (hand-eye), and it does not turn the bodies.
TEST(AverageRotations, EstimatesTheRigAndLeavesItOutOfTheBodies) {
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0.0, 1.0);
  Scene scene = MakeScene(&rng);
  const Eigen::Quaterniond rig_true =
      Exp<double>(kDegToRad * Eigen::Vector3d(2.0, -1.5, 1.0));
  for (RelativeRotation& r : scene.relative) {
    r.q_a_b = rig_true.conjugate() * r.q_a_b * rig_true;  // camera a <- camera b
    r.through_rig = true;
  }
  for (int j = 0; j + 1 < 60; ++j) {
    RelativeRotation r;
    r.a = j;
    r.b = j + 1;
    const Eigen::Vector3d n(noise(rng), noise(rng), noise(rng));
    r.q_a_b = scene.truth[j].conjugate() * scene.truth[j + 1] * Exp<double>(1e-3 * n);
    r.sigma_rad = 1e-3;
    r.robust = false;
    scene.relative.push_back(r);
  }
  Eigen::Quaterniond rig = Eigen::Quaterniond::Identity();  // its prior
  QuaternionVector averaged;
  std::string error;
  ASSERT_TRUE(AverageRotations(scene.prior, scene.relative, {}, &averaged, &error, &rig)) << error;
  // The rig is seen through the gyro turns (1e-3 rad each) over 5 deg steps: a few tenths of a
  // degree, from 2.7.
  EXPECT_LT(AngleBetween(rig, rig_true), 0.3 * kDegToRad);
  EXPECT_LT(WorstAfterGauge(averaged, scene.truth), 0.3 * kDegToRad);
  // Taking the camera pairs for body pairs instead puts the rig into the bodies.
  std::vector<RelativeRotation> as_bodies = scene.relative;
  for (RelativeRotation& r : as_bodies) r.through_rig = false;
  QuaternionVector turned;
  ASSERT_TRUE(AverageRotations(scene.prior, as_bodies, {}, &turned, &error)) << error;
  EXPECT_GT(WorstAfterGauge(turned, scene.truth), 1.0 * kDegToRad);
  // Without q_rig the through-rig pairs are refused.
  EXPECT_FALSE(AverageRotations(scene.prior, scene.relative, {}, &averaged, &error));
  EXPECT_NE(error.find("through the rig"), std::string::npos) << error;
}

TEST(AverageRotations, RefusesBadInput) {
  const QuaternionVector prior(3, Eigen::Quaterniond::Identity());
  QuaternionVector out;
  std::string error;
  RelativeRotation r;
  r.a = 0;
  r.b = 3;
  EXPECT_FALSE(AverageRotations(prior, {r}, {}, &out, &error));
  EXPECT_NE(error.find("measurement 0"), std::string::npos) << error;
  r.b = 0;
  EXPECT_FALSE(AverageRotations(prior, {r}, {}, &out, &error));
  r.b = 1;
  r.sigma_rad = 0.0;
  EXPECT_FALSE(AverageRotations(prior, {r}, {}, &out, &error));
  r.sigma_rad = 1e-3;
  r.q_a_b.coeffs().setConstant(std::nan(""));
  EXPECT_FALSE(AverageRotations(prior, {r}, {}, &out, &error));
  QuaternionVector bad_prior = prior;
  bad_prior[1].coeffs().setZero();
  EXPECT_FALSE(AverageRotations(bad_prior, {}, {}, &out, &error));
  EXPECT_NE(error.find("prior 1"), std::string::npos) << error;
  RotationAveragingOptions options;
  options.prior_sigma_rad = -1.0;
  EXPECT_FALSE(AverageRotations(prior, {}, options, &out, &error));
  EXPECT_NE(error.find("prior_sigma_rad"), std::string::npos) << error;
}

}  // namespace
}  // namespace orientrack
