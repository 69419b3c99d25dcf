#include "manifold/so3_manifold.h"

#include <Eigen/Geometry>

#include "core/quaternion.h"

namespace orientrack {
namespace {

// d(q * [v/2, 1]) / dv for q stored xyzw: column j is (q * e_j) / 2 with e_j a pure quaternion.
Eigen::Matrix<double, 4, 3> RightPlusJacobian(const double* q_xyzw) {
  const double x = q_xyzw[0], y = q_xyzw[1], z = q_xyzw[2], w = q_xyzw[3];
  Eigen::Matrix<double, 4, 3> jacobian;
  // q * i = (w i + x i^2 + y j i + z k i) = (w, z, -y) vec, -x scalar.
  jacobian << w, -z, y,   //
      z, w, -x,           //
      -y, x, w,           //
      -x, -y, -z;
  return 0.5 * jacobian;
}

}  // namespace

bool RightQuaternionManifold::Plus(const double* x, const double* delta,
                                   double* x_plus_delta) const {
  const Eigen::Map<const Eigen::Quaterniond> q(x);
  const Eigen::Map<const Eigen::Vector3d> d(delta);
  Eigen::Map<Eigen::Quaterniond> out(x_plus_delta);
  out = (q * Exp<double>(d)).normalized();
  return true;
}

bool RightQuaternionManifold::PlusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> out(jacobian);
  out = RightPlusJacobian(x);
  return true;
}

bool RightQuaternionManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  const Eigen::Map<const Eigen::Quaterniond> qy(y);
  const Eigen::Map<const Eigen::Quaterniond> qx(x);
  Eigen::Map<Eigen::Vector3d> out(y_minus_x);
  out = Log<double>(qx.conjugate() * qy);
  return true;
}

bool RightQuaternionManifold::MinusJacobian(const double* x, double* jacobian) const {
  // Log(x^-1 y) near y = x is 2 vec(x^-1 y): the transpose of PlusJacobian, times 4.
  Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> out(jacobian);
  out = 4.0 * RightPlusJacobian(x).transpose();
  return true;
}

void LiftTangentJacobian(const double* q_xyzw, const double* tangent, int rows, double* ambient) {
  const Eigen::Matrix<double, 3, 4> lift = 4.0 * RightPlusJacobian(q_xyzw).transpose();
  for (int r = 0; r < rows; ++r) {
    const Eigen::Map<const Eigen::Matrix<double, 1, 3>> row_in(tangent + 3 * r);
    Eigen::Map<Eigen::Matrix<double, 1, 4>> row_out(ambient + 4 * r);
    row_out = row_in * lift;
  }
}

}  // namespace orientrack
