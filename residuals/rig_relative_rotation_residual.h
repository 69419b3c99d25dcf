// A relative rotation measured between two cameras on a rig, against the bodies that carry it:
//   r = sqrt_info * Log(q_a_b^-1 * (q_a * q_rig)^-1 * (q_b * q_rig))    [1], in camera b's frame
// with q_a, q_b world <- body and q_rig body <- camera (R_body_camera). With q_rig free this is
// rotation-only hand-eye calibration: the rig is what turns the bodies' relative rotations into
// the cameras'. Parameter blocks: q_a, q_b, q_rig (4 each, xyzw).
#ifndef ORIENTRACK_RESIDUALS_RIG_RELATIVE_ROTATION_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_RIG_RELATIVE_ROTATION_RESIDUAL_H_

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/quaternion.h"

namespace orientrack {

class RigRelativeRotationResidual {
 public:
  RigRelativeRotationResidual(const Eigen::Quaterniond& q_a_b, double sqrt_info)
      : q_b_a_(q_a_b.conjugate()), sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* q_a, const T* q_b, const T* q_rig, T* residual) const {
    const Eigen::Map<const Quaternion<T>> q_a_map(q_a);
    const Eigen::Map<const Quaternion<T>> q_b_map(q_b);
    const Eigen::Map<const Quaternion<T>> q_rig_map(q_rig);
    const Vector3<T> error = Log<T>(q_b_a_.cast<T>() * q_rig_map.conjugate() *
                                    q_a_map.conjugate() * q_b_map * q_rig_map);
    for (int k = 0; k < 3; ++k) residual[k] = T(sqrt_info_) * error[k];
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Quaterniond& q_a_b, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<RigRelativeRotationResidual, 3, 4, 4, 4>(
        new RigRelativeRotationResidual(q_a_b, sqrt_info));
  }

 private:
  const Eigen::Quaterniond q_b_a_;
  const double sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_RIG_RELATIVE_ROTATION_RESIDUAL_H_
