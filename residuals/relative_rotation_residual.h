// A measured relative rotation between two orientations (a verified frame pair, or the gyro's
// turn between two frames):
//   r = sqrt_info * Log(q_a_b^-1 * q_a^-1 * q_b)     rotation vector in frame b, over sigma [1]
// Parameter blocks: q_a, q_b (4 each, xyzw), both world <- frame.
#ifndef ORIENTRACK_RESIDUALS_RELATIVE_ROTATION_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_RELATIVE_ROTATION_RESIDUAL_H_

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/quaternion.h"

namespace orientrack {

class RelativeRotationResidual {
 public:
  RelativeRotationResidual(const Eigen::Quaterniond& q_a_b, double sqrt_info)
      : q_b_a_(q_a_b.conjugate()), sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* q_a, const T* q_b, T* residual) const {
    const Eigen::Map<const Quaternion<T>> q_a_map(q_a);
    const Eigen::Map<const Quaternion<T>> q_b_map(q_b);
    const Vector3<T> error = Log<T>(q_b_a_.cast<T>() * q_a_map.conjugate() * q_b_map);
    for (int k = 0; k < 3; ++k) residual[k] = T(sqrt_info_) * error[k];
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Quaterniond& q_a_b, double sqrt_info) {
    return new ceres::AutoDiffCostFunction<RelativeRotationResidual, 3, 4, 4>(
        new RelativeRotationResidual(q_a_b, sqrt_info));
  }

 private:
  const Eigen::Quaterniond q_b_a_;
  const double sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_RELATIVE_ROTATION_RESIDUAL_H_
