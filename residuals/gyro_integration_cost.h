// GyroIntegrationResidual (residuals/gyro_integration_residual.h) with analytic Jacobians: the
// same residual,
//   A = q_world_imu_i * dR_ij * Exp(c),   c = J_bias (b - b_lin) + J_gyro theta
//   r = sqrt_info * Log(A^-1 * q_world_imu_j)                                            [rad]
// and, with E = A^-1 q_j, phi = Log(E), R_D = R(dR_ij Exp(c)) (tangents on the right):
//   dr/d(delta_j) =  sqrt_info * Jr^-1(phi)
//   dr/d(delta_i) = -sqrt_info * Jr^-1(phi) R_E^T R_D^T
//   dr/dc         = -sqrt_info * Jr^-1(phi) R_E^T Jr(c)
//   dr/db = dr/dc J_bias,   dr/dtheta = dr/dc J_gyro
// The quaternion blocks are handed to Ceres through LiftTangentJacobian (manifold/so3_manifold.h).
// The autodiff functor is the reference: tests/residuals_test.cc checks that both agree.
// Measured: the autodiff version with its 20-dimensional jets was the most expensive residual.
#ifndef ORIENTRACK_RESIDUALS_GYRO_INTEGRATION_COST_H_
#define ORIENTRACK_RESIDUALS_GYRO_INTEGRATION_COST_H_

#include <cmath>

#include <ceres/sized_cost_function.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/quaternion.h"
#include "manifold/so3_manifold.h"

namespace orientrack {

class GyroIntegrationCost final : public ceres::SizedCostFunction<3, 4, 4, 3, 9> {
 public:
  GyroIntegrationCost(const Eigen::Quaterniond& delta_q_ij, const Eigen::Matrix3d& j_bias,
                      const Eigen::Matrix<double, 3, 9>& j_gyro,
                      const Eigen::Vector3d& bias_lin_rad_s, double sqrt_info)
      : delta_q_ij_(delta_q_ij),
        j_bias_(j_bias),
        j_gyro_(j_gyro),
        bias_lin_rad_s_(bias_lin_rad_s),
        sqrt_info_(sqrt_info) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Eigen::Quaterniond> q_i(parameters[0]);
    const Eigen::Map<const Eigen::Quaterniond> q_j(parameters[1]);
    const Eigen::Map<const Eigen::Vector3d> b(parameters[2]);
    const Eigen::Map<const Eigen::Matrix<double, 9, 1>> theta(parameters[3]);
    const Eigen::Vector3d c = j_bias_ * (b - bias_lin_rad_s_) + j_gyro_ * theta;
    const Eigen::Quaterniond delta = delta_q_ij_ * Exp<double>(c);
    const Eigen::Quaterniond e = (q_i * delta).conjugate() * q_j;
    const Eigen::Vector3d phi = Log<double>(e);
    Eigen::Map<Eigen::Vector3d> r(residuals);
    r = sqrt_info_ * phi;
    if (jacobians == nullptr) return true;

    const Eigen::Matrix3d jr_inv = sqrt_info_ * RightJacobianInverse(phi);
    const Eigen::Matrix3d jr_inv_re_t = jr_inv * e.toRotationMatrix().transpose();
    if (jacobians[0] != nullptr) {
      const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> tangent =
          -jr_inv_re_t * delta.toRotationMatrix().transpose();
      LiftTangentJacobian(parameters[0], tangent.data(), 3, jacobians[0]);
    }
    if (jacobians[1] != nullptr) {
      const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> tangent = jr_inv;
      LiftTangentJacobian(parameters[1], tangent.data(), 3, jacobians[1]);
    }
    if (jacobians[2] != nullptr || jacobians[3] != nullptr) {
      const Eigen::Matrix3d d_c = -jr_inv_re_t * RightJacobian(c);
      if (jacobians[2] != nullptr) {
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> d_bias(jacobians[2]);
        d_bias = d_c * j_bias_;
      }
      if (jacobians[3] != nullptr) {
        Eigen::Map<Eigen::Matrix<double, 3, 9, Eigen::RowMajor>> d_gyro(jacobians[3]);
        d_gyro = d_c * j_gyro_;
      }
    }
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Quaterniond& delta_q_ij,
                                     const Eigen::Matrix3d& j_bias,
                                     const Eigen::Matrix<double, 3, 9>& j_gyro,
                                     const Eigen::Vector3d& bias_lin_rad_s, double sqrt_info) {
    return new GyroIntegrationCost(delta_q_ij, j_bias, j_gyro, bias_lin_rad_s, sqrt_info);
  }

 private:
  const Eigen::Quaterniond delta_q_ij_;
  const Eigen::Matrix3d j_bias_;
  const Eigen::Matrix<double, 3, 9> j_gyro_;
  const Eigen::Vector3d bias_lin_rad_s_;
  const double sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_GYRO_INTEGRATION_COST_H_
