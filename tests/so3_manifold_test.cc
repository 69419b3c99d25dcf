#include "manifold/so3_manifold.h"

#include <random>

#include <ceres/manifold_test_utils.h>
#include <gtest/gtest.h>

#include "core/quaternion.h"

namespace orientrack {
namespace {

constexpr double kToleranceRad = 1e-9;

Eigen::Quaterniond RandomRotation(std::mt19937* rng) {
  std::normal_distribution<double> normal;
  return Eigen::Quaterniond(normal(*rng), normal(*rng), normal(*rng), normal(*rng)).normalized();
}

TEST(RightQuaternionManifold, InvariantsHold) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 0.5);
  const RightQuaternionManifold manifold;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Quaterniond x = RandomRotation(&rng);
    const Eigen::Quaterniond y = x * Exp<double>(Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    const Eigen::Vector3d delta(normal(rng), normal(rng), normal(rng));
    const ceres::Vector x_coeffs = x.coeffs();
    const ceres::Vector y_coeffs = y.coeffs();
    const ceres::Vector delta_tangent = delta;
    using namespace ceres;  // the macro names ceres' matchers unqualified
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x_coeffs, delta_tangent, y_coeffs, 1e-9);
  }
}

TEST(RightQuaternionManifold, PlusPerturbsOnTheRightInRadians) {
  const RightQuaternionManifold manifold;
  const Eigen::Quaterniond x(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  const Eigen::Vector3d delta(0.0, 0.0, 0.3);  // 0.3 rad about body z
  Eigen::Quaterniond out;
  ASSERT_TRUE(manifold.Plus(x.coeffs().data(), delta.data(), out.coeffs().data()));
  const Eigen::Quaterniond expected = x * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(AngleBetween(out, expected), 0.0, kToleranceRad);
}

TEST(LiftTangentJacobian, AmbientTimesPlusJacobianGivesTangentBack) {
  std::mt19937 rng(3);
  const RightQuaternionManifold manifold;
  const Eigen::Quaterniond q = RandomRotation(&rng);
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> tangent;
  tangent << 1, 2, 3, -4, 5, 0.5;
  Eigen::Matrix<double, 2, 4, Eigen::RowMajor> ambient;
  LiftTangentJacobian(q.coeffs().data(), tangent.data(), 2, ambient.data());
  Eigen::Matrix<double, 4, 3, Eigen::RowMajor> plus_jacobian;
  ASSERT_TRUE(manifold.PlusJacobian(q.coeffs().data(), plus_jacobian.data()));
  EXPECT_LT((ambient * plus_jacobian - tangent).norm(), 1e-12);
}

TEST(QuaternionExpLog, RoundTripAndSmallAngleBranch) {
  for (const double angle : {0.0, 1e-9, 1e-5, 0.1, 1.0, 3.0}) {
    const Eigen::Vector3d v = angle * Eigen::Vector3d(0.6, -0.8, 0.0);
    EXPECT_LT((Log<double>(Exp<double>(v)) - v).norm(), 1e-12) << angle;
  }
  // The double cover: q and -q have the same Log.
  const Eigen::Quaterniond q = Exp<double>(Eigen::Vector3d(0.3, -0.2, 0.1));
  const Eigen::Quaterniond minus_q(-q.w(), -q.x(), -q.y(), -q.z());
  EXPECT_LT((Log<double>(q) - Log<double>(minus_q)).norm(), 1e-12);
}

TEST(TiltFromAccelerometer, AlignsBodyUpWithMeasuredGravityAndHasZeroYaw) {
  const Eigen::Vector3d accel_imu = Eigen::Vector3d(0.2, -0.1, 0.95).normalized();
  const Eigen::Quaterniond q = TiltFromAccelerometer(accel_imu);
  EXPECT_LT((q.conjugate() * Eigen::Vector3d::UnitZ() - accel_imu).norm(), 1e-12);
  EXPECT_NEAR(RollPitchYaw(q).z(), 0.0, 1e-9);
}

}  // namespace
}  // namespace orientrack
