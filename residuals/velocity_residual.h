// Observation term, inertial form: the accelerometer's specific force, rotated into the world
// frame and integrated between two nodes, must match the change of velocity plus gravity:
//   r = sqrt_info * (R(q_world_imu_j) v_j - R(q_world_imu_i) (v_i + dv_ij + J_ij e) + g_world T_ij)
//                                                                                        [m/s]
// v_i, v_j: each node's velocity in its own body frame [m/s]; dv_ij = sum_k R(dR_ik) a_k dt_k:
// the specific force of the samples between the nodes, each rotated into node i's body frame by
// the preintegrated gyro [m/s]; g_world = [0, 0, 9.80665] m/s^2 (the specific force at rest
// points up); T_ij [s]. Linear acceleration is then explained by the velocity, not mistaken for
// tilt: a tilt error d leaves g * d * T of velocity that the velocity prior
// (the velocity prior, DiagonalPriorResidual<3>) will not accept.
// Why body-frame velocities: turning the heading of a stretch of the trajectory must turn its
// velocities with it. With world-frame velocities that is a circle in parameter space, which
// Gauss-Newton follows only along its tangent: on BROAD trial 30 every step was a pure heading
// change 0.96 times the previous one (50 iterations, far from converged; more than 200 to
// converge). Body-frame velocities turn with their node, and the same trial converges in 10.
// e: the accelerometer's errors, biases [g] and scale-factor errors [1] (the accelerometer
// reports (I + diag(s)) a + b), entering to first order through J_ij = d dv_ij / d e (3 x 6,
// NodeSegment::j_accel in estimator/preintegration.h).
// sqrt_info = 1 / (sigma_accel * sqrt(T_ij)), sigma_accel the accelerometer noise density.
// Parameter blocks: q_world_imu_i (4, xyzw), q_world_imu_j (4), v_imu_i (3), v_imu_j (3),
// accelerometer errors e (6).
#ifndef ORIENTRACK_RESIDUALS_VELOCITY_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_VELOCITY_RESIDUAL_H_

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/quaternion.h"

namespace orientrack {

class VelocityResidual {
 public:
  VelocityResidual(const Eigen::Vector3d& delta_v_imu_m_s,
                   const Eigen::Matrix<double, 3, 6>& j_accel, double duration_s,
                   double gravity_m_s2, double sqrt_info)
      : delta_v_imu_m_s_(delta_v_imu_m_s),
        j_accel_(j_accel),
        gravity_dv_m_s_(0.0, 0.0, gravity_m_s2 * duration_s),
        sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* q_world_imu_i, const T* q_world_imu_j, const T* v_imu_i,
                  const T* v_imu_j, const T* accel_error, T* residual) const {
    const Eigen::Map<const Quaternion<T>> q_i(q_world_imu_i);
    const Eigen::Map<const Quaternion<T>> q_j(q_world_imu_j);
    const Eigen::Map<const Vector3<T>> v_i(v_imu_i);
    const Eigen::Map<const Vector3<T>> v_j(v_imu_j);
    const Eigen::Map<const Eigen::Matrix<T, 6, 1>> e(accel_error);
    const Vector3<T> dv = delta_v_imu_m_s_.cast<T>() + j_accel_.cast<T>() * e;
    Eigen::Map<Vector3<T>> r(residual);
    r = T(sqrt_info_) * (q_j * v_j - q_i * (v_i + dv) + gravity_dv_m_s_.cast<T>());
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& delta_v_imu_m_s,
                                     const Eigen::Matrix<double, 3, 6>& j_accel, double duration_s,
                                     double gravity_m_s2, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<VelocityResidual, 3, 4, 4, 3, 3, 6>(
        new VelocityResidual(delta_v_imu_m_s, j_accel, duration_s, gravity_m_s2, sqrt_info));
  }

 private:
  const Eigen::Vector3d delta_v_imu_m_s_;
  const Eigen::Matrix<double, 3, 6> j_accel_;
  const Eigen::Vector3d gravity_dv_m_s_;
  const double sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_VELOCITY_RESIDUAL_H_
