// Prior on the gyro error parameters theta (the gyro reports (I + M) times the true rate;
// vec(M) = GyroErrorBasis() theta, estimator/preintegration.h: scale factors, axis
// non-orthogonality, rotation of the gyro triad):
//   r_k = theta_k / sigma_k                                                               [1]
// sqrt_info_k = 1 / sigma_k (0: no information on that parameter).
// Parameter block: theta (9).
#ifndef ORIENTRACK_RESIDUALS_GYRO_ERROR_PRIOR_RESIDUAL_H_
#define ORIENTRACK_RESIDUALS_GYRO_ERROR_PRIOR_RESIDUAL_H_

#include <ceres/autodiff_cost_function.h>
#include <Eigen/Core>

namespace orientrack {

class GyroErrorPriorResidual {
 public:
  explicit GyroErrorPriorResidual(const Eigen::Matrix<double, 9, 1>& sqrt_info)
      : sqrt_info_(sqrt_info) {}

  template <typename T>
  bool operator()(const T* gyro_error, T* residual) const {
    for (int k = 0; k < 9; ++k) residual[k] = T(sqrt_info_[k]) * gyro_error[k];
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Matrix<double, 9, 1>& sqrt_info) {
    return new ceres::AutoDiffCostFunction<GyroErrorPriorResidual, 9, 9>(
        new GyroErrorPriorResidual(sqrt_info));
  }

 private:
  const Eigen::Matrix<double, 9, 1> sqrt_info_;
};

}  // namespace orientrack

#endif  // ORIENTRACK_RESIDUALS_GYRO_ERROR_PRIOR_RESIDUAL_H_
