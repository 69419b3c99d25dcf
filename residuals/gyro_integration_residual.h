// Motion term: orientation change between two trajectory nodes predicted by the gyro samples
// between them (preintegrated, see estimator/preintegration.h):
//   q_pred = q_world_imu_i * dR_ij * Exp(J_bias_ij * (b - b_lin) + J_gyro_ij * theta)
//   r      = sqrt_info * Log(q_pred^-1 * q_world_imu_j)                                  [rad]
// dR_ij    product of Exp((gyro_rad_s - b_lin) * dt_s) over the samples between the nodes;
// J_bias   d dR_ij / d b as a right perturbation [rad per rad/s]; b the gyro bias [rad/s];
// J_gyro   d dR_ij / d theta [rad], 3 x 9; theta the gyro error parameters (scale factors,
//          axis non-orthogonality, rotation; vec(M) = GyroErrorBasis() theta, see
//          estimator/preintegration.h): the gyro reports (I + M) times the true rate, to first
//          order;
// sqrt_info whitens by the integrated gyro noise, 1 / (sigma_gyro * sqrt(T_ij)) for white noise.
// Log forces w >= 0 (double cover) and has a small-angle branch (core/quaternion.h).
// Parameter blocks: q_world_imu_i (4, xyzw), q_world_imu_j (4, xyzw), gyro bias (3, rad/s),
// gyro error parameters theta (9).
#ifndef ORIENTRACK_RESIDUALS_GYRO_INTEGRATION_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_GYRO_INTEGRATION_RESIDUAL_H_

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/quaternion.h"

namespace orientrack {

class GyroIntegrationResidual {
 public:
  GyroIntegrationResidual(const Eigen::Quaterniond& delta_q_ij, const Eigen::Matrix3d& j_bias,
                          const Eigen::Matrix<double, 3, 9>& j_gyro,
                          const Eigen::Vector3d& bias_lin_rad_s, double sqrt_info)
      : delta_q_ij_(delta_q_ij),
        j_bias_(j_bias),
        j_gyro_(j_gyro),
        bias_lin_rad_s_(bias_lin_rad_s),
        sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* q_world_imu_i, const T* q_world_imu_j, const T* bias_rad_s,
                  const T* gyro_error_theta, T* residual) const {
    const Eigen::Map<const Quaternion<T>> q_i(q_world_imu_i);
    const Eigen::Map<const Quaternion<T>> q_j(q_world_imu_j);
    const Eigen::Map<const Vector3<T>> b(bias_rad_s);
    const Eigen::Map<const Eigen::Matrix<T, 9, 1>> theta(gyro_error_theta);
    const Vector3<T> bias_correction =
        j_bias_.cast<T>() * (b - bias_lin_rad_s_.cast<T>()) + j_gyro_.cast<T>() * theta;
    const Quaternion<T> q_pred = q_i * delta_q_ij_.cast<T>() * Exp<T>(bias_correction);
    Eigen::Map<Vector3<T>> r(residual);
    r = T(sqrt_info_) * Log<T>(q_pred.conjugate() * q_j);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Quaterniond& delta_q_ij,
                                     const Eigen::Matrix3d& j_bias,
                                     const Eigen::Matrix<double, 3, 9>& j_gyro,
                                     const Eigen::Vector3d& bias_lin_rad_s, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<GyroIntegrationResidual, 3, 4, 4, 3, 9>(
        new GyroIntegrationResidual(delta_q_ij, j_bias, j_gyro, bias_lin_rad_s, sqrt_info));
  }

 private:
  const Eigen::Quaterniond delta_q_ij_;
  const Eigen::Matrix3d j_bias_;
  const Eigen::Matrix<double, 3, 9> j_gyro_;
  const Eigen::Vector3d bias_lin_rad_s_;
  const double sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_GYRO_INTEGRATION_RESIDUAL_H_
