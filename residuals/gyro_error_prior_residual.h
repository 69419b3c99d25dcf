// Prior on the gyro error matrix M (scale-factor errors on the diagonal, cross-axis sensitivity
// off it; the gyro reports (I + M) times the true rate):
//   r_ab = M_ab / sigma_ab                                                                [1]
// sigma_ab: scale-factor sigma on the diagonal, misalignment sigma off it (Infinity -> 0 info).
// Parameter block: M (9, row-major).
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
  bool operator()(const T* gyro_error_matrix, T* residual) const {
    for (int k = 0; k < 9; ++k) residual[k] = T(sqrt_info_[k]) * gyro_error_matrix[k];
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
