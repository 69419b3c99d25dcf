// Every residual against numeric differentiation (ceres::GradientChecker), with the project's
// manifold on the orientation blocks.
#include <memory>
#include <random>
#include <vector>

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include "manifold/quaternion.h"
#include "manifold/so3_manifold.h"
#include "residuals/bias_prior_residual.h"
#include "residuals/bias_random_walk_residual.h"
#include "residuals/gravity_direction_residual.h"
#include "residuals/gyro_integration_residual.h"
#include "residuals/heading_gauge_residual.h"
#include "residuals/velocity_prior_residual.h"
#include "residuals/velocity_residual.h"

namespace orientrack {
namespace {

constexpr double kRelativePrecision = 1e-6;

Eigen::Quaterniond Rotation(double x, double y, double z) {
  return Exp<double>(Eigen::Vector3d(x, y, z));
}

// Probes `cost` at `parameters`; `is_quaternion[k]` puts RightQuaternionManifold on block k.
void ExpectJacobiansMatchNumericDiff(const ceres::CostFunction& cost,
                                     const std::vector<double*>& parameters,
                                     const std::vector<bool>& is_quaternion) {
  const RightQuaternionManifold manifold;
  std::vector<const ceres::Manifold*> manifolds;
  for (const bool q : is_quaternion) manifolds.push_back(q ? &manifold : nullptr);
  ceres::NumericDiffOptions numeric_options;
  ceres::GradientChecker checker(&cost, &manifolds, numeric_options);
  ceres::GradientChecker::ProbeResults results;
  EXPECT_TRUE(checker.Probe(parameters.data(), kRelativePrecision, &results)) << results.error_log;
}

TEST(GyroIntegrationResidual, ZeroRateEqualOrientationsGiveZeroResidual) {
  const std::unique_ptr<ceres::CostFunction> cost(GyroIntegrationResidual::Create(
      Eigen::Quaterniond::Identity(), -0.1 * Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Zero(),
      Eigen::Vector3d::Zero(), 100.0));
  Eigen::Quaterniond q = Rotation(0.3, 0.2, -1.0);
  Eigen::Vector3d bias = Eigen::Vector3d::Zero(), scale = Eigen::Vector3d::Zero();
  double* parameters[] = {q.coeffs().data(), q.coeffs().data(), bias.data(), scale.data()};
  Eigen::Vector3d residual;
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_LT(residual.norm(), 1e-12);  // and no NaN from the log at exactly zero
}

TEST(GyroIntegrationResidual, JacobianMatchesNumericDiff) {
  Eigen::Matrix3d j_bias, j_scale;
  j_bias << -0.1, 0.01, 0, -0.02, -0.1, 0.003, 0, 0.01, -0.1;
  j_scale << 0.02, 0, 0.01, 0, -0.03, 0, 0.005, 0, 0.01;
  const std::unique_ptr<ceres::CostFunction> cost(GyroIntegrationResidual::Create(
      Rotation(0.05, -0.02, 0.1), j_bias, j_scale, Eigen::Vector3d(0.001, 0, 0), 30.0));
  Eigen::Quaterniond q_i = Rotation(0.3, 0.2, -1.0);
  Eigen::Quaterniond q_j = q_i * Rotation(0.06, -0.01, 0.12);
  Eigen::Vector3d bias(0.002, -0.001, 0.003), scale(0.01, -0.02, 0.005);
  ExpectJacobiansMatchNumericDiff(
      *cost, {q_i.coeffs().data(), q_j.coeffs().data(), bias.data(), scale.data()},
      {true, true, false, false});
  // At the exact solution the small-angle branch of Log gives finite Jacobians (the seed's NaNs
  // came from the closed form there); numeric diff is meaningless on the exact zeros, so check
  // finiteness and the q_j block: d r / d q_j lifted to the tangent is sqrt_info * I.
  q_j = q_i * Rotation(0.05, -0.02, 0.1) *
        Exp<double>(j_bias * (bias - Eigen::Vector3d(0.001, 0, 0)) + j_scale * scale);
  double* parameters[] = {q_i.coeffs().data(), q_j.coeffs().data(), bias.data(), scale.data()};
  Eigen::Vector3d residual;
  Eigen::Matrix<double, 3, 4, Eigen::RowMajor> d_q_i, d_q_j;
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> d_bias, d_scale;
  double* jacobians[] = {d_q_i.data(), d_q_j.data(), d_bias.data(), d_scale.data()};
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), jacobians));
  EXPECT_LT(residual.norm(), 1e-9);
  EXPECT_TRUE(d_q_i.allFinite() && d_q_j.allFinite() && d_bias.allFinite() && d_scale.allFinite());
  const RightQuaternionManifold manifold;
  Eigen::Matrix<double, 4, 3, Eigen::RowMajor> plus_jacobian;
  ASSERT_TRUE(manifold.PlusJacobian(q_j.coeffs().data(), plus_jacobian.data()));
  EXPECT_LT((d_q_j * plus_jacobian - 30.0 * Eigen::Matrix3d::Identity()).norm(), 1e-6);
}

TEST(GravityDirectionResidual, JacobianMatchesNumericDiffAndLevelBodyMatchesUp) {
  const std::unique_ptr<ceres::CostFunction> cost(
      GravityDirectionResidual::Create(Eigen::Vector3d(0.1, -0.2, 0.97).normalized(), 5.0));
  Eigen::Quaterniond q = Rotation(0.2, -0.4, 2.0);
  ExpectJacobiansMatchNumericDiff(*cost, {q.coeffs().data()}, {true});

  const std::unique_ptr<ceres::CostFunction> level(
      GravityDirectionResidual::Create(Eigen::Vector3d::UnitZ(), 1.0));
  Eigen::Quaterniond yawed = Rotation(0, 0, 1.3);  // yaw only: up stays up
  double* parameters[] = {yawed.coeffs().data()};
  Eigen::Vector3d residual;
  ASSERT_TRUE(level->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_LT(residual.norm(), 1e-12);
}

TEST(VelocityResidual, JacobianMatchesNumericDiffAndRestBalancesGravity) {
  const std::unique_ptr<ceres::CostFunction> cost(
      VelocityResidual::Create(Eigen::Vector3d(0.3, -0.1, 1.9), 0.2, 9.80665, 10.0));
  Eigen::Quaterniond q = Rotation(0.1, 0.3, -0.5);
  Eigen::Vector3d v_i(0.1, 0.2, -0.05), v_j(0.12, 0.1, 0.0);
  ExpectJacobiansMatchNumericDiff(*cost, {q.coeffs().data(), v_i.data(), v_j.data()},
                                  {true, false, false});
  // A level body at rest for 0.2 s measures +1 g up: dv = [0, 0, g * 0.2], zero residual.
  const std::unique_ptr<ceres::CostFunction> rest(
      VelocityResidual::Create(Eigen::Vector3d(0, 0, 9.80665 * 0.2), 0.2, 9.80665, 10.0));
  Eigen::Quaterniond level = Rotation(0, 0, 0.4);
  Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  double* parameters[] = {level.coeffs().data(), zero.data(), zero.data()};
  Eigen::Vector3d residual;
  ASSERT_TRUE(rest->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_LT(residual.norm(), 1e-12);
}

TEST(HeadingGaugeResidual, SeesHeadingButNotTilt) {
  const Eigen::Quaterniond reference = Rotation(0.1, -0.2, 0.0);
  const std::unique_ptr<ceres::CostFunction> cost(HeadingGaugeResidual::Create(reference, 1.0));
  double residual = 0;
  Eigen::Quaterniond yawed = Eigen::Quaterniond(Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitZ())) * reference;
  double* yawed_parameters[] = {yawed.coeffs().data()};
  ASSERT_TRUE(cost->Evaluate(yawed_parameters, &residual, nullptr));
  EXPECT_NEAR(residual, 0.25, 1e-12);
  Eigen::Quaterniond tilted = Eigen::Quaterniond(Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitX())) * reference;
  double* tilted_parameters[] = {tilted.coeffs().data()};
  ASSERT_TRUE(cost->Evaluate(tilted_parameters, &residual, nullptr));
  EXPECT_NEAR(residual, 0.0, 1e-12);
  ExpectJacobiansMatchNumericDiff(*cost, {yawed.coeffs().data()}, {true});
}

TEST(BiasResiduals, JacobiansMatchNumericDiff) {
  const std::unique_ptr<ceres::CostFunction> walk(BiasRandomWalkResidual::Create(50.0));
  const std::unique_ptr<ceres::CostFunction> prior(
      BiasPriorResidual::Create(Eigen::Vector3d(0.01, 0, -0.02), Eigen::Vector3d(100, 200, 300)));
  const std::unique_ptr<ceres::CostFunction> velocity(
      VelocityPriorResidual::Create(Eigen::Vector3d::Zero(), 2.0));
  Eigen::Vector3d a(0.001, 0.002, -0.003), b(0.004, -0.001, 0.0);
  ExpectJacobiansMatchNumericDiff(*walk, {a.data(), b.data()}, {false, false});
  ExpectJacobiansMatchNumericDiff(*prior, {a.data()}, {false});
  ExpectJacobiansMatchNumericDiff(*velocity, {b.data()}, {false});
}

}  // namespace
}  // namespace orientrack
