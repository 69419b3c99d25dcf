// Prior on the gyro bias, from a period at rest (the initial static period, or a rest detected
// later, where the gyro's mean is its bias):
//   r = sqrt_info * (b - b_measured)                                                  [1]
// b, b_measured in rad/s; sqrt_info = 1 / sigma [s/rad], one value per body axis.
// Parameter block: b (3).
#ifndef ORIENTRACK_RESIDUALS_BIAS_PRIOR_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_BIAS_PRIOR_RESIDUAL_H_

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>

namespace orientrack {

class BiasPriorResidual {
 public:
  BiasPriorResidual(const Eigen::Vector3d& bias_measured_rad_s, const Eigen::Vector3d& sqrt_info)
      : bias_measured_rad_s_(bias_measured_rad_s), sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* bias_rad_s, T* residual) const {
    for (int k = 0; k < 3; ++k) {
      residual[k] = T(sqrt_info_[k]) * (bias_rad_s[k] - T(bias_measured_rad_s_[k]));
    }
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& bias_measured_rad_s,
                                     const Eigen::Vector3d& sqrt_info) {
    return new ceres::AutoDiffCostFunction<BiasPriorResidual, 3, 3>(
        new BiasPriorResidual(bias_measured_rad_s, sqrt_info));
  }

 private:
  const Eigen::Vector3d bias_measured_rad_s_;
  const Eigen::Vector3d sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_BIAS_PRIOR_RESIDUAL_H_
