// Observation term: the direction of gravity seen by the accelerometer against the one predicted
// by the orientation.
//   r = sqrt_info * (R(q_world_imu)^T e_z - u_imu)                                        [1]
// e_z = [0, 0, 1]: at rest the accelerometer measures +1 g along world up, in the body frame.
// u_imu: the weighted mean of the unit accelerometer directions of the samples a node stands for,
// each rotated into the node's body frame by the preintegrated gyro. For unit directions this one
// residual equals, up to a constant, the sum of the per-sample residuals
// sum_k w_k |R(q_k)^T e_z - a_k/|a_k||^2 it replaces; sqrt_info = sqrt(sum_k w_k) / sigma.
// Parameter block: q_world_imu (4, xyzw).
#ifndef ORIENTRACK_RESIDUALS_GRAVITY_DIRECTION_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_GRAVITY_DIRECTION_RESIDUAL_H_

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/quaternion.h"

namespace orientrack {

class GravityDirectionResidual {
 public:
  GravityDirectionResidual(const Eigen::Vector3d& direction_imu, double sqrt_info)
      : direction_imu_(direction_imu), sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* q_world_imu, T* residual) const {
    const Eigen::Map<const Quaternion<T>> q(q_world_imu);
    const Vector3<T> up_imu = q.conjugate() * Vector3<T>(T(0), T(0), T(1));
    Eigen::Map<Vector3<T>> r(residual);
    r = T(sqrt_info_) * (up_imu - direction_imu_.cast<T>());
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& direction_imu, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<GravityDirectionResidual, 3, 4>(
        new GravityDirectionResidual(direction_imu, sqrt_info));
  }

 private:
  const Eigen::Vector3d direction_imu_;
  const double sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_GRAVITY_DIRECTION_RESIDUAL_H_
