// VelocityResidual (residuals/velocity_residual.h) with analytic Jacobians: the same residual,
//   r = sqrt_info * (R_j v_j - R_i (v_i + dv_ij + J_ij e) + g_world T_ij)               [m/s]
// and, with tangents on the right ((R Exp(d)) x = R x - R [x]_x d to first order):
//   dr/d(delta_i) =  sqrt_info * R_i [v_i + dv_ij + J_ij e]_x   dr/dv_i = -sqrt_info * R_i
//   dr/d(delta_j) = -sqrt_info * R_j [v_j]_x                    dr/dv_j =  sqrt_info * R_j
//   dr/de         = -sqrt_info * R_i J_ij
// The quaternion blocks are handed to Ceres through LiftTangentJacobian (manifold/so3_manifold.h).
// tests/residuals_test.cc checks it against the autodiff functor.
// Measured: the autodiff functor's 14-dimensional jets made it the second most expensive
// residual after the motion term.
#ifndef ORIENTRACK_RESIDUALS_VELOCITY_COST_H_
#define ORIENTRACK_RESIDUALS_VELOCITY_COST_H_

#include <ceres/sized_cost_function.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/quaternion.h"
#include "manifold/so3_manifold.h"

namespace orientrack {

class VelocityCost final : public ceres::SizedCostFunction<3, 4, 4, 3, 3, 6> {
 public:
  VelocityCost(const Eigen::Vector3d& delta_v_imu_m_s, const Eigen::Matrix<double, 3, 6>& j_accel,
               double duration_s, double gravity_m_s2, double sqrt_info)
      : delta_v_imu_m_s_(delta_v_imu_m_s),
        j_accel_(j_accel),
        gravity_dv_m_s_(0.0, 0.0, gravity_m_s2 * duration_s),
        sqrt_info_(sqrt_info) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Matrix3d r_i =
        Eigen::Map<const Eigen::Quaterniond>(parameters[0]).toRotationMatrix();
    const Eigen::Matrix3d r_j =
        Eigen::Map<const Eigen::Quaterniond>(parameters[1]).toRotationMatrix();
    const Eigen::Map<const Eigen::Vector3d> v_i(parameters[2]);
    const Eigen::Map<const Eigen::Vector3d> v_j(parameters[3]);
    const Eigen::Map<const Eigen::Matrix<double, 6, 1>> e(parameters[4]);
    const Eigen::Vector3d v_i_plus_dv = v_i + delta_v_imu_m_s_ + j_accel_ * e;
    Eigen::Map<Eigen::Vector3d> r(residuals);
    r = sqrt_info_ * (r_j * v_j - r_i * v_i_plus_dv + gravity_dv_m_s_);
    if (jacobians == nullptr) return true;

    using RowMajor3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
    if (jacobians[0] != nullptr) {
      const RowMajor3 tangent = sqrt_info_ * r_i * Skew<double>(v_i_plus_dv);
      LiftTangentJacobian(parameters[0], tangent.data(), 3, jacobians[0]);
    }
    if (jacobians[1] != nullptr) {
      const RowMajor3 tangent = -sqrt_info_ * r_j * Skew<double>(v_j);
      LiftTangentJacobian(parameters[1], tangent.data(), 3, jacobians[1]);
    }
    if (jacobians[2] != nullptr) {
      Eigen::Map<RowMajor3> d_v_i(jacobians[2]);
      d_v_i = -sqrt_info_ * r_i;
    }
    if (jacobians[3] != nullptr) {
      Eigen::Map<RowMajor3> d_v_j(jacobians[3]);
      d_v_j = sqrt_info_ * r_j;
    }
    if (jacobians[4] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 3, 6, Eigen::RowMajor>> d_e(jacobians[4]);
      d_e = -sqrt_info_ * r_i * j_accel_;
    }
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& delta_v_imu_m_s,
                                     const Eigen::Matrix<double, 3, 6>& j_accel, double duration_s,
                                     double gravity_m_s2, double sqrt_info) {
    return new VelocityCost(delta_v_imu_m_s, j_accel, duration_s, gravity_m_s2, sqrt_info);
  }

 private:
  const Eigen::Vector3d delta_v_imu_m_s_;
  const Eigen::Matrix<double, 3, 6> j_accel_;
  const Eigen::Vector3d gravity_dv_m_s_;
  const double sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_VELOCITY_COST_H_
