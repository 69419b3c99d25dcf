// The gauge: a 6-axis IMU cannot observe heading, so the first orientation's heading is held at
// that of a reference (tilt from the accelerometer, yaw 0), leaving its tilt free:
//   e = Log(q_world_imu * q_world_ref^-1)           world-frame rotation vector [rad]
//   r = sqrt_info * e_z . e                                                           [1]
// Parameter block: q_world_imu (4, xyzw).
#ifndef ORIENTRACK_RESIDUALS_HEADING_GAUGE_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_HEADING_GAUGE_RESIDUAL_H_

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/quaternion.h"

namespace orientrack {

class HeadingGaugeResidual {
 public:
  HeadingGaugeResidual(const Eigen::Quaterniond& q_world_ref, double sqrt_info)
      : q_ref_world_(q_world_ref.conjugate()), sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* q_world_imu, T* residual) const {
    const Eigen::Map<const Quaternion<T>> q(q_world_imu);
    const Vector3<T> error_world = Log<T>(q * q_ref_world_.cast<T>());
    residual[0] = T(sqrt_info_) * error_world.z();
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Quaterniond& q_world_ref, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<HeadingGaugeResidual, 1, 4>(
        new HeadingGaugeResidual(q_world_ref, sqrt_info));
  }

 private:
  const Eigen::Quaterniond q_ref_world_;
  const double sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_HEADING_GAUGE_RESIDUAL_H_
