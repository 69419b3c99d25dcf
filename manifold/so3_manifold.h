// The manifold of the orientation parameter blocks.
//
// A unit quaternion stored xyzw (Eigen's order, see core/quaternion.h), perturbed on the right
// by a rotation vector in radians, full angle, in the body frame:
//   Plus(q, delta) = q * Exp(delta),   Minus(y, x) = Log(x^-1 * y).
//
// Why not ceres::EigenQuaternionManifold: that one perturbs on the left (world frame) with a
// half-angle tangent. The residuals here are rotation vectors in the body frame (gyro integration,
// predicted gravity in the body), so a right, full-angle tangent makes the tangent Jacobians of the
// motion residual the identity near the solution, keeps every tangent in radians (Levenberg-
// Marquardt's damping then treats all directions alike), and lets analytic cost functions give
// tangent Jacobians directly (see LiftTangentJacobian).
#ifndef ORIENTRACK_MANIFOLD_SO3_MANIFOLD_H_
#define ORIENTRACK_MANIFOLD_SO3_MANIFOLD_H_

#include <ceres/manifold.h>
#include <Eigen/Core>

namespace orientrack {

class RightQuaternionManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 3; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  // 4x3, row-major: d(x * Exp(delta)) / d delta at delta = 0.
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  // 3x4, row-major: d Minus(y, x) / d y at y = x.
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// An analytic cost function that knows its Jacobian with respect to the tangent (3 columns) has to
// hand Ceres one with respect to the ambient xyzw coordinates (4 columns); Ceres then multiplies by
// PlusJacobian. Since PlusJacobian(q) = Q(q) / 2 with orthonormal columns, the ambient Jacobian
// J_tangent * 2 Q(q)^T gives back exactly J_tangent. `tangent` is rows x 3 and `ambient` rows x 4,
// both row-major.
void LiftTangentJacobian(const double* q_xyzw, const double* tangent, int rows, double* ambient);

}  // namespace orientrack

#endif  // ORIENTRACK_MANIFOLD_SO3_MANIFOLD_H_
