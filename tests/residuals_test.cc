// Every residual against numeric differentiation on the tangent space, with the project's
// manifold on the orientation blocks.
#include <memory>
#include <random>
#include <vector>

#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include "core/quaternion.h"
#include "manifold/so3_manifold.h"
#include "residuals/bias_random_walk_residual.h"
#include "residuals/camera_bearing_cost.h"
#include "residuals/camera_bearing_residual.h"
#include "residuals/diagonal_prior_residual.h"
#include "residuals/gravity_direction_residual.h"
#include "residuals/gyro_integration_cost.h"
#include "residuals/gyro_integration_residual.h"
#include "residuals/heading_gauge_residual.h"
#include "residuals/relative_rotation_residual.h"
#include "residuals/rotation_prior_residual.h"
#include "residuals/velocity_cost.h"
#include "residuals/velocity_residual.h"

namespace orientrack {
namespace {

Eigen::Quaterniond Rotation(double x, double y, double z) {
  return Exp<double>(Eigen::Vector3d(x, y, z));
}

// Compares `cost`'s Jacobians at `parameters` with central differences on the tangent space
// (RightQuaternionManifold on the blocks where `is_quaternion[k]`). Our own check rather than
// ceres::GradientChecker: Debian's Ceres 2.1 GradientChecker reads out of bounds (ASan) for
// blocks whose tangent is smaller than the ambient space.
void ExpectJacobiansMatchNumericDiff(const ceres::CostFunction& cost,
                                     const std::vector<double*>& parameters,
                                     const std::vector<bool>& is_quaternion) {
  constexpr double kStep = 1e-6;
  const RightQuaternionManifold manifold;
  const int num_residuals = cost.num_residuals();
  const std::vector<int32_t>& sizes = cost.parameter_block_sizes();
  ASSERT_EQ(sizes.size(), parameters.size());
  std::vector<std::vector<double>> jacobians(sizes.size());
  std::vector<double*> jacobian_pointers;
  for (size_t k = 0; k < sizes.size(); ++k) {
    jacobians[k].resize(num_residuals * sizes[k]);
    jacobian_pointers.push_back(jacobians[k].data());
  }
  std::vector<double> residual(num_residuals), plus(num_residuals), minus(num_residuals);
  ASSERT_TRUE(cost.Evaluate(parameters.data(), residual.data(), jacobian_pointers.data()));
  for (size_t k = 0; k < sizes.size(); ++k) {
    const int ambient = sizes[k];
    const int tangent = is_quaternion[k] ? 3 : ambient;
    // Analytic Jacobian on the tangent: J_ambient * PlusJacobian (or J itself).
    Eigen::MatrixXd analytic = Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(
        jacobians[k].data(), num_residuals, ambient);
    if (is_quaternion[k]) {
      Eigen::Matrix<double, 4, 3, Eigen::RowMajor> plus_jacobian;
      ASSERT_TRUE(manifold.PlusJacobian(parameters[k], plus_jacobian.data()));
      analytic = analytic * plus_jacobian;
    }
    const std::vector<double> original(parameters[k], parameters[k] + ambient);
    for (int d = 0; d < tangent; ++d) {
      for (const double sign : {1.0, -1.0}) {
        Eigen::VectorXd delta = Eigen::VectorXd::Zero(tangent);
        delta[d] = sign * kStep;
        if (is_quaternion[k]) {
          ASSERT_TRUE(manifold.Plus(original.data(), delta.data(), parameters[k]));
        } else {
          for (int a = 0; a < ambient; ++a) parameters[k][a] = original[a] + delta[a];
        }
        ASSERT_TRUE(
            cost.Evaluate(parameters.data(), sign > 0 ? plus.data() : minus.data(), nullptr));
        std::copy(original.begin(), original.end(), parameters[k]);
      }
      for (int r = 0; r < num_residuals; ++r) {
        const double numeric = (plus[r] - minus[r]) / (2 * kStep);
        EXPECT_NEAR(analytic(r, d), numeric, 1e-5 * std::max(1.0, std::abs(numeric)))
            << "block " << k << " residual " << r << " tangent " << d;
      }
    }
  }
}

TEST(GyroIntegrationResidual, ZeroRateEqualOrientationsGiveZeroResidual) {
  const std::unique_ptr<ceres::CostFunction> cost(GyroIntegrationResidual::Create(
      Eigen::Quaterniond::Identity(), -0.1 * Eigen::Matrix3d::Identity(),
      Eigen::Matrix<double, 3, 9>::Zero(), Eigen::Vector3d::Zero(), 100.0));
  Eigen::Quaterniond q = Rotation(0.3, 0.2, -1.0);
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 9, 1> gyro_matrix = Eigen::Matrix<double, 9, 1>::Zero();
  double* parameters[] = {q.coeffs().data(), q.coeffs().data(), bias.data(), gyro_matrix.data()};
  Eigen::Vector3d residual;
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_LT(residual.norm(), 1e-12);  // and no NaN from the log at exactly zero
}

TEST(GyroIntegrationResidual, JacobianMatchesNumericDiff) {
  Eigen::Matrix3d j_bias;
  j_bias << -0.1, 0.01, 0, -0.02, -0.1, 0.003, 0, 0.01, -0.1;
  Eigen::Matrix<double, 3, 9> j_scale;
  j_scale << 0.02, 0, 0.01, 0, -0.03, 0, 0.005, 0, 0.01,  //
      0.001, 0.01, 0, 0.002, 0, -0.01, 0, 0.003, 0.004,   //
      0, 0, 0.02, -0.001, 0.005, 0, 0.01, 0, -0.02;
  const std::unique_ptr<ceres::CostFunction> cost(GyroIntegrationResidual::Create(
      Rotation(0.05, -0.02, 0.1), j_bias, j_scale, Eigen::Vector3d(0.001, 0, 0), 30.0));
  Eigen::Quaterniond q_i = Rotation(0.3, 0.2, -1.0);
  Eigen::Quaterniond q_j = q_i * Rotation(0.06, -0.01, 0.12);
  Eigen::Vector3d bias(0.002, -0.001, 0.003);
  Eigen::Matrix<double, 9, 1> scale;
  scale << 0.01, -0.002, 0.001, 0.003, -0.02, 0.0, -0.001, 0.002, 0.005;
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
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> d_bias;
  Eigen::Matrix<double, 3, 9, Eigen::RowMajor> d_scale;
  double* jacobians[] = {d_q_i.data(), d_q_j.data(), d_bias.data(), d_scale.data()};
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), jacobians));
  EXPECT_LT(residual.norm(), 1e-9);
  EXPECT_TRUE(d_q_i.allFinite() && d_q_j.allFinite() && d_bias.allFinite() && d_scale.allFinite());
  const RightQuaternionManifold manifold;
  Eigen::Matrix<double, 4, 3, Eigen::RowMajor> plus_jacobian;
  ASSERT_TRUE(manifold.PlusJacobian(q_j.coeffs().data(), plus_jacobian.data()));
  EXPECT_LT((d_q_j * plus_jacobian - 30.0 * Eigen::Matrix3d::Identity()).norm(), 1e-6);
}

TEST(GyroIntegrationCost, AnalyticJacobiansMatchAutodiffAndNumericDiff) {
  Eigen::Matrix3d j_bias;
  j_bias << -0.2, 0.01, 0, -0.02, -0.2, 0.003, 0, 0.01, -0.2;
  Eigen::Matrix<double, 3, 9> j_gyro;
  j_gyro << 0.02, 0, 0.01, 0, -0.03, 0, 0.005, 0, 0.01,  //
      0.001, 0.01, 0, 0.002, 0, -0.01, 0, 0.003, 0.004,  //
      0, 0, 0.02, -0.001, 0.005, 0, 0.01, 0, -0.02;
  const Eigen::Quaterniond delta_q = Rotation(0.3, -0.2, 0.5);
  const Eigen::Vector3d bias_lin(0.001, 0, 0);
  const std::unique_ptr<ceres::CostFunction> analytic(
      GyroIntegrationCost::Create(delta_q, j_bias, j_gyro, bias_lin, 25.0));
  const std::unique_ptr<ceres::CostFunction> autodiff(
      GyroIntegrationResidual::Create(delta_q, j_bias, j_gyro, bias_lin, 25.0));
  Eigen::Quaterniond q_i = Rotation(0.3, 0.2, -1.0);
  Eigen::Vector3d bias(0.02, -0.01, 0.03);
  Eigen::Matrix<double, 9, 1> m;
  m << 0.01, -0.002, 0.001, 0.003, -0.02, 0.0, -0.001, 0.002, 0.005;
  for (const double mismatch_rad : {0.4, 1e-3, 0.0}) {
    Eigen::Quaterniond q_j = q_i * delta_q * Exp<double>(j_bias * (bias - bias_lin) + j_gyro * m) *
                             Rotation(mismatch_rad, -0.5 * mismatch_rad, 0.3 * mismatch_rad);
    double* parameters[] = {q_i.coeffs().data(), q_j.coeffs().data(), bias.data(), m.data()};
    Eigen::Vector3d r_analytic, r_autodiff;
    Eigen::Matrix<double, 3, 4, Eigen::RowMajor> a0, a1, d0, d1;
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> a2, d2;
    Eigen::Matrix<double, 3, 9, Eigen::RowMajor> a3, d3;
    double* analytic_jacobians[] = {a0.data(), a1.data(), a2.data(), a3.data()};
    double* autodiff_jacobians[] = {d0.data(), d1.data(), d2.data(), d3.data()};
    ASSERT_TRUE(analytic->Evaluate(parameters, r_analytic.data(), analytic_jacobians));
    ASSERT_TRUE(autodiff->Evaluate(parameters, r_autodiff.data(), autodiff_jacobians));
    EXPECT_LT((r_analytic - r_autodiff).norm(), 1e-10);
    // Quaternion blocks compare on the tangent space (both lift through PlusJacobian).
    const RightQuaternionManifold manifold;
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> p_i, p_j;
    ASSERT_TRUE(manifold.PlusJacobian(q_i.coeffs().data(), p_i.data()));
    ASSERT_TRUE(manifold.PlusJacobian(q_j.coeffs().data(), p_j.data()));
    EXPECT_LT((a0 * p_i - d0 * p_i).norm(), 1e-7) << mismatch_rad;
    EXPECT_LT((a1 * p_j - d1 * p_j).norm(), 1e-7) << mismatch_rad;
    EXPECT_LT((a2 - d2).norm(), 1e-6) << mismatch_rad;
    EXPECT_LT((a3 - d3).norm(), 1e-6) << mismatch_rad;
    if (mismatch_rad > 0.01) {
      ExpectJacobiansMatchNumericDiff(*analytic,
                                      {parameters[0], parameters[1], parameters[2], parameters[3]},
                                      {true, true, false, false});
    }
  }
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

// A made-up accelerometer error Jacobian for the tests (NodeSegment::j_accel's shape).
Eigen::Matrix<double, 3, 6> TestAccelJacobian() {
  Eigen::Matrix<double, 3, 6> j;
  j << -1.9, 0.1, 0.0, -0.1, 0.02, 0.3,  //
      -0.1, -1.9, 0.2, 0.01, -0.05, 0.1,  //
      0.0, 0.3, -1.95, 0.0, 0.04, -1.8;
  return j;
}

TEST(VelocityResidual, JacobianMatchesNumericDiffAndRestBalancesGravity) {
  const Eigen::Matrix<double, 3, 6> j_accel = TestAccelJacobian();
  const std::unique_ptr<ceres::CostFunction> cost(
      VelocityResidual::Create(Eigen::Vector3d(0.3, -0.1, 1.9), j_accel, 0.2, 9.80665, 10.0));
  Eigen::Quaterniond q_i = Rotation(0.1, 0.3, -0.5), q_j = Rotation(0.15, 0.2, -0.3);
  Eigen::Vector3d v_i(0.1, 0.2, -0.05), v_j(0.12, 0.1, 0.0);
  Eigen::Matrix<double, 6, 1> e;
  e << 0.01, -0.02, 0.005, 0.01, 0.0, -0.02;
  ExpectJacobiansMatchNumericDiff(
      *cost, {q_i.coeffs().data(), q_j.coeffs().data(), v_i.data(), v_j.data(), e.data()},
      {true, true, false, false, false});
  // A level body at rest for 0.2 s measures +1 g up: dv = [0, 0, g * 0.2], zero residual.
  const std::unique_ptr<ceres::CostFunction> rest(VelocityResidual::Create(
      Eigen::Vector3d(0, 0, 9.80665 * 0.2), j_accel, 0.2, 9.80665, 10.0));
  Eigen::Quaterniond level = Rotation(0, 0, 0.4);
  Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 6, 1> no_error = Eigen::Matrix<double, 6, 1>::Zero();
  double* parameters[] = {level.coeffs().data(), level.coeffs().data(), zero.data(), zero.data(),
                          no_error.data()};
  Eigen::Vector3d residual;
  ASSERT_TRUE(rest->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_LT(residual.norm(), 1e-12);
  // Constant body-frame velocity through a 0.3 rad turn: the world velocity turns with the body;
  // dv (what the accelerometer integrates) is that change of world velocity plus gravity, in
  // node i's frame, so the residual is zero.
  const Eigen::Quaterniond turned = Rotation(0, 0, 0.4 + 0.3);
  const Eigen::Vector3d u(0.5, 0.0, 0.0);
  const Eigen::Vector3d dv =
      Eigen::Vector3d(0, 0, 9.80665 * 0.2) + level.conjugate() * (turned * u - level * u);
  const std::unique_ptr<ceres::CostFunction> turning(
      VelocityResidual::Create(dv, j_accel, 0.2, 9.80665, 10.0));
  Eigen::Quaterniond q_turned = turned;
  Eigen::Vector3d u_i = u, u_j = u;
  double* turning_parameters[] = {level.coeffs().data(), q_turned.coeffs().data(), u_i.data(),
                                  u_j.data(), no_error.data()};
  ASSERT_TRUE(turning->Evaluate(turning_parameters, residual.data(), nullptr));
  EXPECT_LT(residual.norm(), 1e-12);
  // An accelerometer error shifts dv by J e, in node i's frame.
  double* error_parameters[] = {level.coeffs().data(), q_turned.coeffs().data(), u_i.data(),
                                u_j.data(), e.data()};
  ASSERT_TRUE(turning->Evaluate(error_parameters, residual.data(), nullptr));
  EXPECT_LT((residual + 10.0 * (level * (j_accel * e))).norm(), 1e-12);
}

TEST(VelocityCost, AnalyticJacobiansMatchAutodiffAndNumericDiff) {
  const Eigen::Vector3d dv(0.3, -0.1, 1.9);
  const Eigen::Matrix<double, 3, 6> j_accel = TestAccelJacobian();
  const std::unique_ptr<ceres::CostFunction> analytic(
      VelocityCost::Create(dv, j_accel, 0.2, 9.80665, 10.0));
  const std::unique_ptr<ceres::CostFunction> autodiff(
      VelocityResidual::Create(dv, j_accel, 0.2, 9.80665, 10.0));
  Eigen::Quaterniond q_i = Rotation(0.1, 0.3, -0.5), q_j = Rotation(-0.2, 0.25, 1.1);
  Eigen::Vector3d v_i(0.1, 0.2, -0.05), v_j(0.4, -0.3, 0.2);
  Eigen::Matrix<double, 6, 1> e;
  e << -0.01, 0.02, 0.03, -0.01, 0.02, 0.0;
  double* parameters[] = {q_i.coeffs().data(), q_j.coeffs().data(), v_i.data(), v_j.data(),
                          e.data()};
  Eigen::Vector3d r_analytic, r_autodiff;
  Eigen::Matrix<double, 3, 4, Eigen::RowMajor> a0, a1, d0, d1;
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> a2, a3, d2, d3;
  Eigen::Matrix<double, 3, 6, Eigen::RowMajor> a4, d4;
  double* analytic_jacobians[] = {a0.data(), a1.data(), a2.data(), a3.data(), a4.data()};
  double* autodiff_jacobians[] = {d0.data(), d1.data(), d2.data(), d3.data(), d4.data()};
  ASSERT_TRUE(analytic->Evaluate(parameters, r_analytic.data(), analytic_jacobians));
  ASSERT_TRUE(autodiff->Evaluate(parameters, r_autodiff.data(), autodiff_jacobians));
  EXPECT_LT((r_analytic - r_autodiff).norm(), 1e-12);
  const RightQuaternionManifold manifold;
  Eigen::Matrix<double, 4, 3, Eigen::RowMajor> p_i, p_j;
  ASSERT_TRUE(manifold.PlusJacobian(q_i.coeffs().data(), p_i.data()));
  ASSERT_TRUE(manifold.PlusJacobian(q_j.coeffs().data(), p_j.data()));
  EXPECT_LT((a0 * p_i - d0 * p_i).norm(), 1e-10);
  EXPECT_LT((a1 * p_j - d1 * p_j).norm(), 1e-10);
  EXPECT_LT((a2 - d2).norm(), 1e-12);
  EXPECT_LT((a3 - d3).norm(), 1e-12);
  EXPECT_LT((a4 - d4).norm(), 1e-12);
  ExpectJacobiansMatchNumericDiff(
      *analytic, {parameters[0], parameters[1], parameters[2], parameters[3], parameters[4]},
      {true, true, false, false, false});
}

TEST(HeadingGaugeResidual, SeesHeadingButNotTilt) {
  const Eigen::Quaterniond reference = Rotation(0.1, -0.2, 0.0);
  const std::unique_ptr<ceres::CostFunction> cost(HeadingGaugeResidual::Create(reference, 1.0));
  double residual = 0;
  Eigen::Quaterniond yawed =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitZ())) * reference;
  double* yawed_parameters[] = {yawed.coeffs().data()};
  ASSERT_TRUE(cost->Evaluate(yawed_parameters, &residual, nullptr));
  EXPECT_NEAR(residual, 0.25, 1e-12);
  Eigen::Quaterniond tilted =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitX())) * reference;
  double* tilted_parameters[] = {tilted.coeffs().data()};
  ASSERT_TRUE(cost->Evaluate(tilted_parameters, &residual, nullptr));
  EXPECT_NEAR(residual, 0.0, 1e-12);
  ExpectJacobiansMatchNumericDiff(*cost, {yawed.coeffs().data()}, {true});
}

TEST(DiagonalPriorResidual, JacobianMatchesNumericDiffAndWeighsEachEntry) {
  Eigen::Matrix<double, 9, 1> sqrt_info;
  sqrt_info << 300, 0, 0, 0, 300, 0, 0, 0, 300;
  const std::unique_ptr<ceres::CostFunction> cost(DiagonalPriorResidual<9>::Create(sqrt_info));
  Eigen::Matrix<double, 9, 1> m;
  m << 0.01, 0.002, 0, 0, -0.01, 0.001, 0, 0, 0.003;
  ExpectJacobiansMatchNumericDiff(*cost, {m.data()}, {false});
  double* parameters[] = {m.data()};
  Eigen::Matrix<double, 9, 1> residual;
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_NEAR(residual[0], 3.0, 1e-12);
  EXPECT_EQ(residual[1], 0.0);
  EXPECT_NEAR(residual[8], 0.9, 1e-12);
}

TEST(DiagonalPriorResidual, SubtractsTheMeanBeforeWeighing) {
  const std::unique_ptr<ceres::CostFunction> cost(DiagonalPriorResidual<3>::Create(
      Eigen::Vector3d(0.01, 0.0, -0.02), Eigen::Vector3d(100, 200, 300)));
  Eigen::Vector3d b(0.02, 0.001, -0.02);
  double* parameters[] = {b.data()};
  Eigen::Vector3d residual;
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_NEAR(residual[0], 1.0, 1e-12);  // 100 * (0.02 - 0.01)
  EXPECT_NEAR(residual[1], 0.2, 1e-12);  // 200 * 0.001
  EXPECT_NEAR(residual[2], 0.0, 1e-12);
}

TEST(BiasResiduals, JacobiansMatchNumericDiff) {
  const std::unique_ptr<ceres::CostFunction> walk(BiasRandomWalkResidual::Create(50.0));
  const std::unique_ptr<ceres::CostFunction> prior(DiagonalPriorResidual<3>::Create(
      Eigen::Vector3d(0.01, 0, -0.02), Eigen::Vector3d(100, 200, 300)));
  const std::unique_ptr<ceres::CostFunction> velocity(
      DiagonalPriorResidual<3>::Create(Eigen::Vector3d::Constant(2.0)));
  Eigen::Vector3d a(0.001, 0.002, -0.003), b(0.004, -0.001, 0.0);
  ExpectJacobiansMatchNumericDiff(*walk, {a.data(), b.data()}, {false, false});
  ExpectJacobiansMatchNumericDiff(*prior, {a.data()}, {false});
  ExpectJacobiansMatchNumericDiff(*velocity, {b.data()}, {false});
}

// A frame 40 % into a 0.2 s node segment, anchored at a 20 ms time offset, the body turning.
CameraFrameAnchor TestAnchor() {
  CameraFrameAnchor anchor;
  anchor.delta_q_partial = Rotation(0.01, -0.02, 0.05);
  anchor.delta_q_segment = Rotation(0.03, -0.05, 0.11);
  anchor.rate_body_rad_s = Eigen::Vector3d(0.3, -0.2, 0.6);
  anchor.fraction = 0.4;
  anchor.duration_s = 0.2;
  anchor.dt0_s = 0.02;
  return anchor;
}

TEST(CameraBearingResidual, JacobianMatchesNumericDiffAndTrueDirectionGivesZero) {
  const CameraFrameAnchor anchor = TestAnchor();
  Eigen::Quaterniond q_k = Rotation(0.2, -0.1, 1.0);
  Eigen::Quaterniond q_k1 = q_k * anchor.delta_q_segment * Rotation(0.002, 0.001, -0.003);
  Eigen::Quaterniond q_bc = Rotation(0.03, -0.02, 0.05);
  double dt_s = 0.02;  // at the anchor: no shift
  // The body at the capture instant, as the model defines it, and a direction it sees.
  const Eigen::Vector3d mismatch =
      Log<double>(anchor.delta_q_segment.conjugate() * q_k.conjugate() * q_k1);
  const Eigen::Quaterniond q_wb =
      q_k * anchor.delta_q_partial * Exp<double>(anchor.fraction * mismatch);
  const Eigen::Vector3d u_camera = Eigen::Vector3d(1.0, 0.2, -0.1).normalized();
  Eigen::Vector3d l = (q_wb * q_bc) * u_camera;
  const std::unique_ptr<ceres::CostFunction> cost(
      CameraBearingResidual::Create(anchor, u_camera, 1000.0));
  double* parameters[] = {q_k.coeffs().data(), q_k1.coeffs().data(), q_bc.coeffs().data(), &dt_s,
                          l.data()};
  Eigen::Vector2d residual;
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_LT(residual.norm(), 1e-9);
  // Away from the solution, in every block (the time offset shifted by 8 ms).
  dt_s = 0.028;
  l = Eigen::Vector3d(0.9, 0.3, -0.05).normalized();
  ExpectJacobiansMatchNumericDiff(
      *cost, {q_k.coeffs().data(), q_k1.coeffs().data(), q_bc.coeffs().data(), &dt_s, l.data()},
      {true, true, true, false, false});
  // A 1 mrad turn of the camera about an axis orthogonal to the ray: |r| = 1 mrad * sqrt_info.
  dt_s = 0.02;
  l = (q_wb * q_bc) * u_camera;
  Eigen::Quaterniond turned = q_bc * Rotation(0.0, 0.0, 1e-3);
  double* turned_parameters[] = {q_k.coeffs().data(), q_k1.coeffs().data(),
                                 turned.coeffs().data(), &dt_s, l.data()};
  ASSERT_TRUE(cost->Evaluate(turned_parameters, residual.data(), nullptr));
  const double expected = 1000.0 * 1e-3 * u_camera.cross(Eigen::Vector3d::UnitZ()).norm();
  EXPECT_NEAR(residual.norm(), expected, 1e-3 * expected);
}

TEST(CameraBearingCost, AnalyticJacobiansMatchAutodiffAndNumericDiff) {
  const CameraFrameAnchor anchor = TestAnchor();
  const Eigen::Vector3d u_camera = Eigen::Vector3d(0.2, 0.95, -0.1).normalized();
  const std::unique_ptr<ceres::CostFunction> analytic(
      CameraBearingCost::Create(anchor, u_camera, 1000.0));
  const std::unique_ptr<ceres::CostFunction> autodiff(
      CameraBearingResidual::Create(anchor, u_camera, 1000.0));
  const RightQuaternionManifold manifold;
  Eigen::Quaterniond q_k = Rotation(0.2, -0.1, 1.0);
  Eigen::Quaterniond q_bc = Rotation(0.03, -0.02, 0.05);
  // Node mismatch 0 to 0.3 rad, time offsets at and 8 ms off the anchor's, a ray 0 to 0.5 rad
  // from where the camera looks (and not of unit length: the ambient Jacobian of l).
  for (const double mismatch_rad : {0.0, 1e-3, 0.3}) {
    for (double dt_s : {0.02, 0.028}) {
      for (const double ray_error_rad : {0.0, 0.5}) {
        Eigen::Quaterniond q_k1 =
            q_k * anchor.delta_q_segment *
            Rotation(mismatch_rad, -0.5 * mismatch_rad, 0.2 * mismatch_rad);
        Eigen::Vector3d l = 1.3 * (q_k * anchor.delta_q_partial * q_bc *
                                   Rotation(ray_error_rad, 0.0, -ray_error_rad) * u_camera);
        double* parameters[] = {q_k.coeffs().data(), q_k1.coeffs().data(),
                                q_bc.coeffs().data(), &dt_s, l.data()};
        Eigen::Vector2d r_analytic, r_autodiff;
        Eigen::Matrix<double, 2, 4, Eigen::RowMajor> a[3], d[3];
        Eigen::Vector2d a_dt, d_dt;
        Eigen::Matrix<double, 2, 3, Eigen::RowMajor> a_l, d_l;
        double* analytic_jacobians[] = {a[0].data(), a[1].data(), a[2].data(), a_dt.data(),
                                        a_l.data()};
        double* autodiff_jacobians[] = {d[0].data(), d[1].data(), d[2].data(), d_dt.data(),
                                        d_l.data()};
        ASSERT_TRUE(analytic->Evaluate(parameters, r_analytic.data(), analytic_jacobians));
        ASSERT_TRUE(autodiff->Evaluate(parameters, r_autodiff.data(), autodiff_jacobians));
        EXPECT_LT((r_analytic - r_autodiff).norm(), 1e-9);
        // Quaternion blocks compare on the tangent space (both lift through PlusJacobian).
        for (int k = 0; k < 3; ++k) {
          Eigen::Matrix<double, 4, 3, Eigen::RowMajor> plus;
          ASSERT_TRUE(manifold.PlusJacobian(parameters[k], plus.data()));
          EXPECT_LT((a[k] * plus - d[k] * plus).norm(), 1e-6 * (1.0 + (d[k] * plus).norm()))
              << "block " << k << ", mismatch " << mismatch_rad << ", dt " << dt_s;
        }
        EXPECT_LT((a_dt - d_dt).norm(), 1e-6 * (1.0 + d_dt.norm())) << mismatch_rad;
        EXPECT_LT((a_l - d_l).norm(), 1e-6 * (1.0 + d_l.norm())) << mismatch_rad;
        if (mismatch_rad > 0.01 && ray_error_rad > 0) {
          ExpectJacobiansMatchNumericDiff(*analytic,
                                          {parameters[0], parameters[1], parameters[2],
                                           parameters[3], parameters[4]},
                                          {true, true, true, false, false});
        }
      }
    }
  }
}

TEST(RotationPriorResidual, ZeroAtThePriorAndJacobianMatchesNumericDiff) {
  const Eigen::Quaterniond prior = Rotation(0.05, -0.02, 0.01);
  const std::unique_ptr<ceres::CostFunction> cost(RotationPriorResidual::Create(prior, 10.0));
  Eigen::Quaterniond q = prior;
  double* parameters[] = {q.coeffs().data()};
  Eigen::Vector3d residual;
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_LT(residual.norm(), 1e-12);
  q = prior * Rotation(0.01, 0.0, 0.0);
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_NEAR(residual.x(), 0.1, 1e-9);
  ExpectJacobiansMatchNumericDiff(*cost, {q.coeffs().data()}, {true});
}

TEST(RelativeRotationResidual, ZeroForTheMeasuredTurnAndJacobianMatchesNumericDiff) {
  const Eigen::Quaterniond q_a_b = Rotation(0.3, -0.1, 0.2);
  const std::unique_ptr<ceres::CostFunction> cost(RelativeRotationResidual::Create(q_a_b, 100.0));
  Eigen::Quaterniond q_a = Rotation(0.5, 1.0, -2.0);
  Eigen::Quaterniond q_b = q_a * q_a_b;
  double* parameters[] = {q_a.coeffs().data(), q_b.coeffs().data()};
  Eigen::Vector3d residual;
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_LT(residual.norm(), 1e-12);
  // A turn of 0.01 rad about b's z beyond the measured one reads as 0.01 / sigma on z; the double
  // cover does not change it.
  q_b = q_a * q_a_b * Rotation(0.0, 0.0, 0.01);
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_NEAR(residual.z(), 1.0, 1e-9);
  EXPECT_NEAR(residual.head<2>().norm(), 0.0, 1e-9);
  q_b.coeffs() = -q_b.coeffs();
  ASSERT_TRUE(cost->Evaluate(parameters, residual.data(), nullptr));
  EXPECT_NEAR(residual.z(), 1.0, 1e-9);
  ExpectJacobiansMatchNumericDiff(*cost, {q_a.coeffs().data(), q_b.coeffs().data()},
                                  {true, true});
}

}  // namespace
}  // namespace orientrack
