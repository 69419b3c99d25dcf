// Prior on a rotation (the camera's mounting, R_body_camera) around a given mean:
//   r = sqrt_info * Log(q_prior^-1 * q)     rotation vector in the rotated frame, over sigma [1]
// Parameter block: q (4, xyzw).
#ifndef ORIENTRACK_RESIDUALS_ROTATION_PRIOR_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_ROTATION_PRIOR_RESIDUAL_H_

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/quaternion.h"

namespace orientrack {

class RotationPriorResidual {
 public:
  RotationPriorResidual(const Eigen::Quaterniond& q_prior, double sqrt_info)
      : q_prior_inverse_(q_prior.conjugate()), sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* q, T* residual) const {
    const Eigen::Map<const Quaternion<T>> q_map(q);
    const Vector3<T> error = Log<T>(q_prior_inverse_.cast<T>() * q_map);
    for (int k = 0; k < 3; ++k) residual[k] = T(sqrt_info_) * error[k];
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Quaterniond& q_prior, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<RotationPriorResidual, 3, 4>(
        new RotationPriorResidual(q_prior, sqrt_info));
  }

 private:
  const Eigen::Quaterniond q_prior_inverse_;
  const double sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_ROTATION_PRIOR_RESIDUAL_H_
