// CameraBearingResidual (residuals/camera_bearing_residual.h) with analytic Jacobians: the same
// residual,
//   q_wb = q_k * delta_q_p * A * B,   A = Exp(f m),  B = Exp(-shift w),  shift = dt - dt0
//   m    = Log(E),  E = delta_q_k^-1 X,  X = q_k^-1 q_k+1,  f = f0 - shift / T
//   p    = R(q_wb q_bc)^T l,   r = sqrt_info * B^T (p / |p| - u)
// With tangents on the right (q Exp(delta)) and D = delta_q_p A B:
//   dr/dp        = sqrt_info * B^T (I - n n^T) / |p|,   n = p / |p|
//   dr/d(q_wc)   = dr/dp [p]x,   dr/d(q_wb) = dr/d(q_wc) R_bc^T =: G
//   dr/d(q_k+1)  = G R_B^T Jr(f m) f Jr^-1(m)
//   dr/d(q_k)    = G (R_D^T - R_B^T Jr(f m) f Jr^-1(m) R_X^T)
//   dr/d(q_bc)   = dr/d(q_wc)
//   dr/d(dt)     = G (-R_B^T Jr(f m) m / T - w)
//   dr/dl        = dr/dp R(q_wb q_bc)^T          (ambient: Ceres applies the sphere's manifold)
// The quaternion blocks are handed to Ceres through LiftTangentJacobian (manifold/so3_manifold.h).
// The autodiff functor is the reference: tests/residuals_test.cc checks that both agree.
// Measured: the autodiff version with its 16-dimensional jets took two thirds of a vision solve's
// iterations (course recording 3, 47.6k observations: 0.095 s per Jacobian evaluation).
#ifndef ORIENTRACK_RESIDUALS_CAMERA_BEARING_COST_H_
#define ORIENTRACK_RESIDUALS_CAMERA_BEARING_COST_H_

#include <ceres/sized_cost_function.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/quaternion.h"
#include "manifold/so3_manifold.h"
#include "residuals/camera_bearing_residual.h"

namespace orientrack {

class CameraBearingCost final : public ceres::SizedCostFunction<2, 4, 4, 4, 1, 3> {
 public:
  CameraBearingCost(const CameraFrameAnchor& anchor, const Eigen::Vector3d& bearing_camera,
                    double sqrt_info)
      : anchor_(anchor),
        u_(bearing_camera.normalized()),
        basis_t_(BearingTangentBasis(u_)),
        sqrt_info_(sqrt_info) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    using Matrix23 = Eigen::Matrix<double, 2, 3>;
    using Jacobian4 = Eigen::Matrix<double, 2, 3, Eigen::RowMajor>;
    const Eigen::Map<const Eigen::Quaterniond> q_k(parameters[0]);
    const Eigen::Map<const Eigen::Quaterniond> q_k1(parameters[1]);
    const Eigen::Map<const Eigen::Quaterniond> q_bc(parameters[2]);
    const double shift_s = parameters[3][0] - anchor_.dt0_s;
    const Eigen::Map<const Eigen::Vector3d> l(parameters[4]);
    const double f = anchor_.fraction - shift_s / anchor_.duration_s;
    const Eigen::Quaterniond x = q_k.conjugate() * q_k1;
    const Eigen::Vector3d m = Log<double>(anchor_.delta_q_segment.conjugate() * x);
    const Eigen::Vector3d fm = f * m;
    const Eigen::Quaterniond b = Exp<double>(Eigen::Vector3d(-shift_s * anchor_.rate_body_rad_s));
    const Eigen::Quaterniond d = anchor_.delta_q_partial * Exp<double>(fm) * b;
    const Eigen::Matrix3d r_wc = (q_k * d * q_bc).toRotationMatrix();
    const Eigen::Vector3d p = r_wc.transpose() * l;
    const double inverse_norm = 1.0 / p.norm();
    const Eigen::Vector3d n = p * inverse_norm;
    Eigen::Map<Eigen::Vector2d> r(residuals);
    r = sqrt_info_ * basis_t_ * (n - u_);
    if (jacobians == nullptr) return true;

    const Matrix23 d_p =
        (sqrt_info_ * inverse_norm) * (basis_t_ - (basis_t_ * n) * n.transpose());
    const Matrix23 d_camera = d_p * Skew<double>(p);
    const Matrix23 d_body = d_camera * q_bc.toRotationMatrix().transpose();
    // The body's turn per unit change of f m.
    const Matrix23 d_fm = d_body * b.toRotationMatrix().transpose() * RightJacobian(fm);
    if (jacobians[0] != nullptr || jacobians[1] != nullptr) {
      const Matrix23 d_next = f * d_fm * RightJacobianInverse(m);
      if (jacobians[0] != nullptr) {
        const Jacobian4 tangent = d_body * d.toRotationMatrix().transpose() -
                                  d_next * x.toRotationMatrix().transpose();
        LiftTangentJacobian(parameters[0], tangent.data(), 2, jacobians[0]);
      }
      if (jacobians[1] != nullptr) {
        const Jacobian4 tangent = d_next;
        LiftTangentJacobian(parameters[1], tangent.data(), 2, jacobians[1]);
      }
    }
    if (jacobians[2] != nullptr) {
      const Jacobian4 tangent = d_camera;
      LiftTangentJacobian(parameters[2], tangent.data(), 2, jacobians[2]);
    }
    if (jacobians[3] != nullptr) {
      Eigen::Map<Eigen::Vector2d> d_dt(jacobians[3]);
      d_dt = -d_fm * m / anchor_.duration_s - d_body * anchor_.rate_body_rad_s;
    }
    if (jacobians[4] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> d_l(jacobians[4]);
      d_l = d_p * r_wc.transpose();
    }
    return true;
  }

  static ceres::CostFunction* Create(const CameraFrameAnchor& anchor,
                                     const Eigen::Vector3d& bearing_camera, double sqrt_info) {
    return new CameraBearingCost(anchor, bearing_camera, sqrt_info);
  }

 private:
  const CameraFrameAnchor anchor_;
  const Eigen::Vector3d u_;
  const Eigen::Matrix<double, 2, 3> basis_t_;  // rows b1^T, b2^T (the functor's)
  const double sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_CAMERA_BEARING_COST_H_
